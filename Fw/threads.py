"""Threads in virtual time: code that can wait in the middle of a port call.

In F Prime a thread that invokes a `block` port whose queue is full is suspended inside the
call until the receiver's thread makes room (and a thread that calls a guarded port another
thread is in waits for its mutex). Here one scheduler (SimPy) runs everything, so each thread of
the model runs in a greenlet driven by a SimPy process: waiting switches back to the scheduler
with the SimPy event to wait for, and the process switches into the thread again when that
event fires, in virtual time, at that point of the call.

Threads: an active component's task (`ComponentBase._thread`), a timer's callback and input
handed over by another OS thread (`Runtime.after/every/post/deliver`: each one as if on a thread
of its own, run by a reusable worker), and `Runtime.thread(fn)` (a sender of the simulation's or
a test's own). Code on no thread (a rate-group tick, a test's direct call, start-up) cannot
wait: a full `block` queue asserts there, as F Prime's would for a caller that must not block.
"""
from __future__ import annotations

from typing import Callable

from greenlet import GreenletExit, getcurrent, greenlet


class ThreadHalted(GreenletExit):
    """Unwinds a waiting thread whose component was powered off (it never runs again)."""


class CannotWait(RuntimeError):
    """Code that is on no thread of the simulation would have to wait."""


class SimThread(greenlet):
    """One thread of the model. `wait(event)` (from inside it) suspends it until the SimPy
    event fires. `waiting_on` is what it waits for (a queue's room, a guarded port): the
    resource whose `_fw_blocker` is the thread that has to progress first (deadlock checks)."""

    def __init__(self, runtime, name: str, fn: Callable | None = None, *args):
        super().__init__()
        self.runtime = runtime
        self.name = name
        self.waiting_on = None
        self.waiting_event = None
        self.halted = False
        self._fn, self._args = fn, args

    def set_job(self, fn: Callable, *args) -> None:
        self._fn, self._args = fn, args

    def run(self):
        return self._fn(*self._args)

    def wait(self, event):
        """Suspends this thread (call it from inside) until the SimPy event fires."""
        return self.parent.switch(event)

    def block_on(self, resource, event) -> None:
        """Waits for `event` on behalf of `resource` (a full queue, a busy guard); a thread
        powered off meanwhile is unwound (ThreadHalted)."""
        self.waiting_on, self.waiting_event = resource, event
        try:
            self.parent.switch(event)
        finally:
            self.waiting_on = self.waiting_event = None
        if self.halted:
            raise ThreadHalted(self.name)

    def halt(self) -> None:
        """Its component was powered off: if it waits, it is unwound at once."""
        self.halted = True
        event = self.waiting_event
        if event is not None and not event.triggered:
            event.succeed()


def current_thread() -> SimThread | None:
    """The simulation thread running now, or None (a tick, a test's direct call, start-up)."""
    here = getcurrent()
    return here if isinstance(here, SimThread) else None


def drive(thread: SimThread):
    """The SimPy process of a thread: runs it until it waits, yields what it waits for,
    switches into it again when that fires, until it ends."""
    thread.parent = getcurrent()   # the scheduler's greenlet: where waiting switches to
    event = thread.switch()
    while not thread.dead:
        yield event
        event = thread.switch()


def would_deadlock(thread: SimThread, resource) -> bool:
    """True if `thread` waiting for `resource` closes a cycle of threads waiting for each other
    (F Prime would hang there for ever: here it asserts)."""
    seen = 0
    while resource is not None and seen < 1000:
        blocker = resource._fw_blocker
        if blocker is None:
            return False
        if blocker is thread:
            return True
        event = getattr(blocker, "waiting_event", None)   # None: a caller on no thread
        if event is None or event.triggered:
            return False   # it runs, or is about to: no cycle now
        resource = blocker.waiting_on
        seen += 1
    return False


_IDLE = object()


class _Worker(SimThread):
    """A reusable thread for callbacks (timers, posted input): one job after another."""

    def run(self):
        job = self.parent.switch(_IDLE)
        while True:
            fn, args = job
            fn(*args)
            job = self.parent.switch(_IDLE)


class Workers:
    """Runs each callback as if on a thread of its own: a worker from the pool runs it; if it
    has to wait, a SimPy process takes the worker over until it is done, and the pool lends
    another to the next callback. Switching into an idle worker costs far less than a new
    greenlet."""

    def __init__(self, runtime):
        self.runtime = runtime
        self._idle: list[_Worker] = []

    def call(self, name: str, fn: Callable, *args) -> None:
        worker = self._idle.pop() if self._idle else self._new()
        worker.name = name
        result = worker.switch((fn, args))
        if result is _IDLE:
            self._idle.append(worker)
        else:
            self.runtime.env.process(self._finish(worker, result))

    def _new(self) -> _Worker:
        worker = _Worker(self.runtime, "worker")
        worker.parent = getcurrent()   # the scheduler's greenlet
        worker.switch()
        return worker

    def _finish(self, worker: _Worker, event):
        while True:
            yield event
            event = worker.switch()
            if event is _IDLE:
                self._idle.append(worker)
                return
