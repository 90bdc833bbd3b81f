"""Threads in virtual time: code that can wait in the middle of a port call.

In F Prime a thread that invokes a `block` port whose queue is full is suspended inside the
call until the receiver's thread makes room (and a thread that calls a guarded port another
thread is in waits for its mutex). Here one scheduler (SimPy) runs every thread's work, one
event at a time, so normally nothing needs switching: handlers are plain calls, as fast as
ever. The scheduler's loop runs in a greenlet (`Loop`); when code has to wait, the loop it is
on stops right there, inside the call, and becomes that waiting thread, and a fresh loop
carries on with the next events. When the SimPy event the thread waits for fires, the loop
running at that moment finishes its event and hands over to the waiting one, which goes on
from inside its call and carries the loop on. A wait costs two greenlet switches; a call that
does not wait costs nothing.

Which thread is waiting: an active component's (its handler, and whatever passive code it
called, is suspended), or that of a timer's callback, of input handed over by another OS
thread (`Runtime.post/deliver`), or of `Runtime.thread(fn)`. Code outside the scheduler's loop
(a test's direct call, start-up) and rate-group ticks cannot wait: a full `block` queue
asserts there.
"""
from __future__ import annotations

from greenlet import getcurrent, greenlet
from simpy.core import EmptySchedule, StopSimulation


class ThreadHalted(BaseException):
    """Unwinds a waiting thread whose component was powered off (it never runs again); no
    handler's `except Exception` stops it, the component's thread loop ends on it."""


class CannotWait(RuntimeError):
    """Code that is on no thread of the simulation would have to wait."""


class HandOver(Exception):
    """Raised out of a finished event by the loop that hands over to a waiting thread."""

    def __init__(self, target: "Loop"):
        super().__init__()
        self.target = target


class Loop(greenlet):
    """A greenlet running the scheduler's loop; one that waits inside a call is a thread.

    `waiting_on` is what it waits for (a queue's room, a guarded port: a resource whose
    `_fw_blocker` is the thread that must progress first), `component` the component whose
    thread it is (None: a timer's, a posted callback's)."""

    def __init__(self, runtime, until):
        super().__init__()
        self.runtime = runtime
        self.until = until
        self.waiting_on = None
        self.waiting_event = None
        self.component = None
        self.halted = False

    @property
    def name(self) -> str:
        return f"{self.component.name} thread" if self.component is not None else "a thread"

    def run(self):
        # SimPy's run loop (Runtime._run registered the end of the run with `until`).
        env = self.runtime.env
        try:
            while True:
                env.step()
        except StopSimulation as stop:
            return stop.args[0]
        except EmptySchedule:
            raise RuntimeError(f'No scheduled events left but "until" event was not '
                               f'triggered: {self.until}') from None
        except HandOver as hand_over:
            # This loop's work is done: it ends into the thread that may go on, which
            # carries the loop on from where it waited.
            self.parent = hand_over.target
            return None


def current_loop() -> Loop | None:
    here = getcurrent()
    return here if isinstance(here, Loop) else None


def wait_here(runtime, resource, event) -> None:
    """Suspends the thread running now (the current loop) until `event` fires; the loop is
    carried on by a fresh one meanwhile. The caller checked that it can wait."""
    me = getcurrent()
    component = me.component = runtime._running
    me.waiting_on, me.waiting_event = resource, event
    if component is not None:
        component._blocked_in = me
    env = runtime.env
    event.callbacks.append(lambda _event: env.fw_ready.append(me))
    carry_on = Loop(runtime, runtime._until)
    carry_on.parent = me.parent
    try:
        carry_on.switch()
    finally:
        me.waiting_on = me.waiting_event = None
        if component is not None:
            component._blocked_in = None
        runtime._running = component
    if me.halted:
        me.halted = False
        raise ThreadHalted(me.name)


def who_blocks(resource):
    """The thread a waiter for `resource` depends on, if that thread is waiting itself:
    (the component or loop, what it waits for), else None."""
    blocker = resource._fw_blocker
    if blocker is None:
        return None
    loop = blocker if isinstance(blocker, Loop) else getattr(blocker, "_blocked_in", None)
    if loop is None or loop.waiting_event is None or loop.waiting_event.triggered:
        return None   # it runs, or is about to
    return loop


def would_deadlock(runtime, resource) -> bool:
    """True if the running thread waiting for `resource` closes a cycle of threads waiting
    for each other (F Prime would hang there for ever: here it asserts)."""
    me_loop, me_component = getcurrent(), runtime._running
    for _ in range(1000):
        blocker = resource._fw_blocker
        if blocker is None:
            return False
        if blocker is me_loop or (me_component is not None and blocker is me_component):
            return True
        loop = who_blocks(resource)
        if loop is None:
            return False
        resource = loop.waiting_on
    return False
