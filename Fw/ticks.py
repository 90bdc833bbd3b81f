"""The base ticks of the rate-group drivers, and the skipping of idle ones.

Every `Svc.RateGroupDriver` of a runtime takes its base tick from one `Ticker`. A tick is an
event of its own priority, processed after every ordinary event of the same instant, in both
modes, so the order of a run's events does not depend on the mode:

- tick by tick (`skip=False`): every tick is real: the driver runs and calls its rate groups.
- skip: at a tick, each driver first works out from its rate groups' members' declarations
  (`ComponentBase.idle_until`) the next tick at which a rate group has a member with work. If
  that is not this tick, the tick is *virtual*: nothing runs, the next tick event is the busy
  one, and the counts of the ticks in between (driver ticks, rate-group cycles) are accounted
  in bulk when next looked at. Any input to a consulted component (a port call, a command, a
  timer of its own) wakes its driver for the next cycle not yet past of the rate group that
  consulted it (`Waker`), where the driver looks again.

Why a virtual tick is one whose cycles would have done nothing: the decision is taken at the
tick's own slot, after everything else of its instant, from the members' state at that
moment; the rate groups' cycles would have run right after, and with every member idle they
change nothing. If any clock on an instant must tick for real, every clock on it does, so no
rate group runs in an instant where another's virtual tick assumed nothing would change.
"""
from __future__ import annotations

from typing import Callable, Protocol

import simpy

# SimPy runs same-instant events by (priority, insertion); its own are URGENT (0) and NORMAL (1).
TICK_PRIORITY = 2


class TickClient(Protocol):
    """What a clock needs from its driver (Svc.RateGroupDriver implements it)."""

    name: str

    def clock_tick(self) -> None:
        """A real tick: run the dividers and call the rate groups."""

    def clock_skipped(self, count: int) -> None:
        """`count` virtual ticks went by: account them (counters only, nothing runs)."""

    def clock_horizon(self, tick_us: int, period_us: int) -> int | None:
        """How many ticks from the one at tick_us are idle (0: that one is busy), or None:
        all of them, until a wake."""

    def clock_count(self, ahead: int) -> int:
        """The tick count (as the dividers see it) of the tick `ahead` ticks after the first
        one not yet accounted."""


class Clock:
    """One driver's tick grid: `first_us + k * period_us`, k = 0, 1, 2, ..."""

    def __init__(self, ticker: "Ticker", client: TickClient, period_us: int, first_us: int,
                 skip: bool):
        self.ticker = ticker
        self.client = client
        self.period_us = period_us
        self.first_us = first_us
        self.skip = skip
        self.accounted = 0                  # ticks accounted so far: the next tick's index
        self.next_real: int | None = None   # time of the tick event this clock waits for
        self.last_real: int | None = None   # time of its last real tick
        self.cancelled = False
        self._wakers: dict[tuple[int, int], Waker] = {}

    def time_of(self, index: int) -> int:
        return self.first_us + index * self.period_us

    def _index_at_or_after(self, time_us: int) -> int:
        if time_us <= self.first_us:
            return 0
        return -(-(time_us - self.first_us) // self.period_us)

    # --------------------------------------------------------------- accounting
    def catch_up(self) -> None:
        """Accounts the virtual ticks that are past (strictly before now)."""
        if self.cancelled:
            return
        past = self._index_at_or_after(self.ticker.runtime.now_us)
        if past > self.accounted:
            count = past - self.accounted
            self.accounted = past
            self.client.clock_skipped(count)

    def _horizon(self, now: int) -> int | None:
        """Ticks from the one at `now` that are idle (0: busy now), asking the driver. A
        declaration that fails counts as busy (a live deployment logs it and runs on)."""
        runtime = self.ticker.runtime
        self.ticker.consulting = self.waker()   # the driver narrows it to each rate group
        try:
            return self.client.clock_horizon(now, self.period_us)
        except Exception as error:  # noqa: BLE001 - the tick must still happen
            if not runtime.keep_running:
                raise
            runtime.faults.append((f"{getattr(self.client, 'name', 'driver')} idle check", error))
            return 0
        finally:
            self.ticker.consulting = None

    def _tick(self, now: int) -> None:
        self.accounted += 1
        self.last_real = now
        self.request(self.time_of(self.accounted))
        self.client.clock_tick()

    def request(self, time_us: int | None) -> None:
        self.next_real = time_us
        if time_us is not None:
            self.ticker._ensure_tick(time_us)

    # -------------------------------------------------------------------- waking
    def waker(self, divisor: int = 1, offset: int = 0) -> "Waker":
        """What a component consulted for the rate group on (divisor, offset) keeps, to wake
        this clock at that group's next cycle when an input reaches it."""
        key = (divisor, offset)
        waker = self._wakers.get(key)
        if waker is None:
            waker = self._wakers[key] = Waker(self, divisor, offset)
        return waker

    def wake(self) -> None:
        """Something may have become busy on any tick: look again at the first not yet past."""
        self.waker().wake()

    def cancel(self) -> None:
        """The driver stopped: no more ticks (its deployment was shut down)."""
        self.cancelled = True
        self.next_real = None
        if self in self.ticker.clocks:
            self.ticker.clocks.remove(self)


class Waker:
    """Wakes a clock for the next cycle of one rate group (ticks t with t % divisor == offset,
    t the driver's tick count) when something reaches a component that group depends on."""

    __slots__ = ("clock", "divisor", "offset", "due_us")

    def __init__(self, clock: Clock, divisor: int, offset: int):
        self.clock, self.divisor, self.offset = clock, divisor, offset
        self.due_us: int | None = None   # the group's first cycle not yet past, when last asked

    def wake(self) -> None:
        clock = self.clock
        if clock.cancelled or not clock.skip:
            return
        ticker = clock.ticker
        now = ticker.runtime.env.now
        due = self.due_us
        # The group's next cycle is a function of time alone: reuse it until it is past.
        if due is None or due < now or (due == now and ticker.last_tick_us == now):
            due = self.due_us = self._first_cycle(now)
        wanted = clock.next_real
        if wanted is None or wanted > due:
            clock.request(due)

    def _first_cycle(self, now: int) -> int:
        clock = self.clock
        index = max(clock.accounted, clock._index_at_or_after(now))
        if clock.time_of(index) == now and clock.ticker.last_tick_us == now:
            index += 1   # this instant's tick slot is past
        if self.divisor > 1:
            count = clock.client.clock_count(index - clock.accounted)
            index += (self.offset - count) % self.divisor
        return clock.time_of(index)


class Ticker:
    """The tick events of every clock on one runtime."""

    def __init__(self, runtime):
        self.runtime = runtime
        self.clocks: list[Clock] = []
        self.consulting: Waker | None = None   # who to wake, while a horizon is asked for
        self.last_tick_us: int | None = None   # instant of the last tick slot processed
        self.real_ticks = 0                    # instants at which the drivers ran
        self._ticks: dict[int, simpy.Event] = {}

    def add(self, client: TickClient, period_us: int, *, skip: bool) -> Clock:
        """A clock whose first tick is one period from now."""
        if period_us <= 0:
            raise ValueError(f"period must be positive, got {period_us}")
        clock = Clock(self, client, int(period_us), self.runtime.now_us + int(period_us), skip)
        self.clocks.append(clock)
        clock.request(clock.first_us)
        return clock

    def wake_all(self) -> None:
        """Anything may have changed (a thread went on after waiting inside a call, in the
        middle of whichever components it was in): every clock looks again at its first
        tick not yet past."""
        for clock in list(self.clocks):
            clock.wake()

    def _ensure_tick(self, time_us: int) -> None:
        if time_us not in self._ticks:
            env = self.runtime.env
            event = simpy.Event(env)
            event._ok = True
            event._value = None
            event.callbacks.append(self._on_tick)
            env.schedule(event, TICK_PRIORITY, time_us - env.now)
            self._ticks[time_us] = event

    def _on_tick(self, event: simpy.Event) -> None:
        runtime = self.runtime
        runtime.may_wait = False   # a tick never waits (F Prime's driver runs off a timer)
        try:
            self._tick_slot()
        finally:
            runtime.may_wait = True

    def _tick_slot(self) -> None:
        now = self.runtime.now_us
        del self._ticks[now]
        if not any(clock.next_real == now for clock in self.clocks):
            return   # every clock that asked for this instant has moved on
        self.last_tick_us = now
        here = [clock for clock in self.clocks if self._on_grid(clock, now)]
        for clock in here:
            clock.catch_up()
        horizons = {}
        busy = False
        for clock in here:
            if not clock.skip:
                busy = True
                break
            horizons[clock] = clock._horizon(now)
            if horizons[clock] == 0:
                busy = True
                break
        if busy:
            self.real_ticks += 1
            for clock in here:
                self._guard(clock, "tick", clock._tick, now)
            return
        for clock, ahead in horizons.items():   # all idle: this tick is virtual for all
            clock.request(None if ahead is None else clock.time_of(clock.accounted + ahead))

    @staticmethod
    def _on_grid(clock: Clock, now: int) -> bool:
        offset = now - clock.first_us
        return offset >= 0 and offset % clock.period_us == 0 and clock.time_of(clock.accounted) <= now

    def _guard(self, clock: Clock, what: str, function: Callable, *args):
        return self.runtime.guarded(f"{getattr(clock.client, 'name', 'driver')} {what}",
                                    function, *args)
