"""The scheduler: deterministic discrete-event simulation in virtual time (SimPy).

The clock is an integer count of microseconds. In virtual mode a run goes as
fast as the host allows and is repeatable; in paced mode the same topology is
tied to the wall clock (optionally accelerated) for live ground sessions, and
other threads (the TCP link) hand work to the scheduler through `post`, which
a poller drains inside the simulation so components only ever run on the
scheduler's thread.

Code run by the scheduler can wait inside a port call in virtual time (a full `block` queue,
a guarded port another thread is in): the scheduler's loop runs in a greenlet that becomes
the waiting thread while a fresh one carries on (Fw/threads.py).

Rate-group drivers take their base tick from the runtime's `ticker` (Fw/ticks.py), which in
virtual and paced time alike lets idle rate-group cycles go by without running them.
"""
from __future__ import annotations

import collections
import logging
import threading
from typing import Callable, Generator

import simpy
import simpy.rt
from simpy.core import URGENT, StopSimulation

import Fw.time
from Fw.threads import HandOver, Loop
from Fw.time import Time

log = logging.getLogger("Fw.runtime")

US_PER_S = 1_000_000

# 2026-01-01T00:00:00Z: a fixed epoch keeps virtual runs repeatable.
DEFAULT_EPOCH_S = 1_767_225_600


def seconds(value: float) -> int:
    """Seconds to the scheduler's integer microseconds."""
    return int(round(value * US_PER_S))


class _CountingEnvironment(simpy.Environment):
    """SimPy's environment, counting the events it processes (the benchmark's measure of work);
    after an event, a thread whose wait has ended takes the loop over (Fw/threads.py)."""

    events_processed = 0
    fw_ready: list

    def step(self) -> None:
        self.events_processed += 1
        simpy.Environment.step(self)
        if self.fw_ready:
            raise HandOver(self.fw_ready.pop(0))


class _CountingRealtimeEnvironment(simpy.rt.RealtimeEnvironment):
    events_processed = 0
    fw_ready: list

    def step(self) -> None:
        self.events_processed += 1
        simpy.rt.RealtimeEnvironment.step(self)
        if self.fw_ready:
            raise HandOver(self.fw_ready.pop(0))


def _wake_owner(callback: Callable) -> None:
    """A timer of a component ran: whatever it changed, its rate group must look again."""
    owner = getattr(callback, "__self__", None)
    if getattr(owner, "_idle_watchers", None):
        owner._idle_notify()


class Timer:
    """A scheduled callback that can be cancelled before it fires."""

    def __init__(self):
        self.cancelled = False
        self.fired = False

    def cancel(self) -> None:
        self.cancelled = True


class Runtime:
    def __init__(self, *, paced: bool = False, acceleration: float = 1.0,
                 epoch_s: int | None = None, time_base: int | None = None,
                 poll_us: int = 2_000, keep_running: bool | None = None):
        if acceleration <= 0:
            raise ValueError(f"acceleration must be positive, got {acceleration}")
        self.paced = paced
        self.acceleration = acceleration
        if paced:
            # One simulation unit is one microsecond.
            self.env = _CountingRealtimeEnvironment(factor=1e-6 / acceleration, strict=False)
        else:
            self.env = _CountingEnvironment()
        # Threads whose wait has ended, in order: each takes the loop over after an event.
        self.env.fw_ready = []
        if epoch_s is None:
            import time as _time
            epoch_s = int(_time.time()) if paced else DEFAULT_EPOCH_S
        self.epoch_us = epoch_s * US_PER_S
        # Workstation time unless told: the model's TimeBase.TB_WORKSTATION_TIME.
        self.time_base = Fw.time.TB_WORKSTATION_TIME if time_base is None else time_base
        self.poll_us = poll_us
        self._posted: collections.deque = collections.deque()
        self._poller_started = False
        self._stop = threading.Event()
        # A live deployment survives a component's exception (logged, the rest runs on, as a
        # flight computer would after an assert's reset of one task); a test run stops on it.
        self.keep_running = paced if keep_running is None else keep_running
        self.faults: list[tuple[str, BaseException]] = []
        # The active component whose thread runs now (None: a timer, a posted callback...),
        # the current run's end (a thread that waits has the loop carried on to it), and
        # whether code that runs now may wait at all (not in a rate-group tick).
        self._running = None
        self._until: simpy.Event | None = None
        self.may_wait = True
        self._ticker = None
        self._time_of_us = None
        self._time: Time | None = None

    @property
    def ticker(self):
        """The base ticks of this runtime's rate-group drivers (Fw/ticks.py)."""
        if self._ticker is None:
            from Fw.ticks import Ticker
            self._ticker = Ticker(self)
        return self._ticker

    @property
    def events_processed(self) -> int:
        """Scheduler events processed so far: what a run cost, independent of the host."""
        return self.env.events_processed

    def guarded(self, where: str, callback: Callable, *args):
        """Runs callback(*args); with keep_running, an exception is recorded and logged."""
        if not self.keep_running:
            return callback(*args)
        try:
            return callback(*args)
        except Exception as error:  # noqa: BLE001 - any component fault must not stop the rest
            self.faults.append((where, error))
            log.exception("fault in %s (the deployment keeps running)", where)
            return None

    # ------------------------------------------------------------------ clock
    @property
    def now_us(self) -> int:
        return int(self.env.now)

    def now_time(self) -> Time:
        now = self.env.now
        if now != self._time_of_us:   # many time tags are read in one instant: make one
            self._time_of_us = now
            self._time = Time.from_microseconds(self.epoch_us + int(now), self.time_base)
        return self._time

    # ------------------------------------------------------------- scheduling
    def event(self) -> simpy.Event:
        return self.env.event()

    def process(self, generator: Generator) -> simpy.Process:
        return self.env.process(generator)

    def timeout(self, delay_us: int) -> simpy.Event:
        return self.env.timeout(int(delay_us))

    def after(self, delay_us: int, callback: Callable, *args) -> Timer:
        """Calls callback(*args) after delay_us of virtual time."""
        if delay_us < 0:
            raise ValueError(f"negative delay {delay_us}")
        timer = Timer()

        def fire(_event):
            if not timer.cancelled:
                timer.fired = True
                _wake_owner(callback)
                self.guarded(getattr(callback, "__qualname__", "timer"), callback, *args)
        self.env.timeout(int(delay_us)).callbacks.append(fire)
        return timer

    def every(self, period_us: int, callback: Callable, *args) -> Timer:
        """Calls callback(*args) every period_us, first after one period."""
        if period_us <= 0:
            raise ValueError(f"period must be positive, got {period_us}")
        timer = Timer()

        def loop():
            while not timer.cancelled:
                yield self.env.timeout(int(period_us))
                if not timer.cancelled:
                    _wake_owner(callback)
                    self.guarded(getattr(callback, "__qualname__", "timer"), callback, *args)
        self.env.process(loop())
        return timer

    # ------------------------------------------------- other threads -> scheduler
    def post(self, callback: Callable, *args) -> None:
        """Thread-safe: runs callback(*args) in the simulation soon, as if on the posting
        thread (it may wait inside a port call; later posts do not wait for it)."""
        self._posted.append((callback, args))

    def thread(self, fn: Callable, *args) -> simpy.Process:
        """Runs fn(*args) from now (in virtual time) as a thread of its own, one that can
        wait inside a port call (a full `block` queue): a sender of a simulation or a test.
        The process it returns fires when fn has returned."""
        def run():
            self.guarded(getattr(fn, "__qualname__", "thread"), fn, *args)
            yield from ()
        return self.env.process(run())

    def deliver(self, callback: Callable, *args, stop: threading.Event | None = None,
                poll_s: float = 0.05) -> bool:
        """Thread-safe, with back-pressure: posts callback(*args), then blocks the calling
        thread until it has run to its end, including any wait for room in a full `block`
        queue on the way, as F Prime's reader thread is blocked inside its port call. A
        reader thread calling this before it reads again (the ground link's) lets the
        kernel's flow control hold the sender back instead of the flight side dropping.
        Returns False if `stop` was set while waiting."""
        done = threading.Event()

        def run():
            try:
                callback(*args)
            finally:
                done.set()
        run.__qualname__ = getattr(callback, "__qualname__", "posted")
        self.post(run)
        while not done.wait(poll_s):
            if stop is not None and stop.is_set():
                return False
        return True

    def enable_external_input(self) -> None:
        if self._poller_started:
            return
        self._poller_started = True

        def run(callback, args):
            _wake_owner(callback)
            self.guarded(getattr(callback, "__qualname__", "posted"), callback, *args)

        def poller():
            while True:
                while self._posted:
                    # Each in an event of its own: one that waits holds back no other.
                    event = self.env.event()
                    event.callbacks.append(lambda _e, job=self._posted.popleft(): run(*job))
                    event.succeed()
                yield self.env.timeout(self.poll_us)
        self.env.process(poller())

    # ------------------------------------------------------------------ runs
    def _run(self, until: simpy.Event):
        """SimPy's run, in a loop greenlet (Fw/threads.py): whichever loop carries the run to
        its end returns here."""
        if until.callbacks is None:
            return until.value   # already processed
        until.callbacks.append(StopSimulation.callback)
        outer, self._until = self._until, until
        try:
            return Loop(self, until).switch()
        finally:
            self._until = outer

    def _at(self, until_us: int) -> simpy.Event:
        """The event ending a run at until_us (as SimPy's own run makes it)."""
        at = int(until_us)
        if at <= self.env.now:
            raise ValueError(f"until ({at}) must be greater than the current simulation time")
        event = simpy.Event(self.env)
        event._ok = True
        event._value = None
        self.env.schedule(event, URGENT, at - self.env.now)
        return event

    def run_until(self, until_us: int) -> None:
        self._run(self._at(until_us))

    def run_for(self, duration_us: int) -> None:
        self._run(self._at(self.now_us + int(duration_us)))

    def run_until_event(self, event: simpy.Event, limit_us: int | None = None) -> bool:
        """Runs until event fires (True) or the limit passes (False)."""
        if limit_us is None:
            self._run(event)
            return True
        deadline = self.env.timeout(int(limit_us))
        self._run(self.env.any_of([event, deadline]))
        return event.triggered

    def stop(self) -> None:
        """Thread-safe: ends run_forever."""
        self._stop.set()

    def run_forever(self, slice_us: int = 100_000) -> None:
        """Runs (paced) until stop() is called."""
        while not self._stop.is_set():
            self.run_for(slice_us)
