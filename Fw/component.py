"""Component base classes generated from the FPP model.

`component_base("Svc.CmdDispatcher")` returns a class carrying F Prime's
generated names for that component: `<port>_out`, `<port>_handlerBase`,
`<CMD>_cmdHandler` (to implement), `cmdResponse_out`, `log_<SEVERITY>_<Event>`,
`tlmWrite_<Channel>`, `paramGet_<Param>`, `regCommands`, `loadParameters`.
The implementation subclasses it and writes the handlers.

Semantics follow F Prime: sync and guarded input ports run in the caller;
async ports and async commands are queued and dispatched by the component's
thread (active) or by an explicit dispatch (queued); the queue is bounded and
its overflow honours the model's queue-full behaviour.
"""
from __future__ import annotations

import collections
import heapq
import itertools
import logging
import math
from typing import Any, Callable

from greenlet import getcurrent

from Fw.packets import model_enum
from Fw.spec import (CommandSpec, ComponentSpec, EventSpec, PortSpec, build_spec,
                     format_event, spec_for)
from Fw.threads import CannotWait, Loop, ThreadHalted, current_loop, wait_here, would_deadlock
from Fw.time import Time
from Fw.types import SerializationError, deserialize_args, serialize_args, truncate_utf8

log = logging.getLogger("Fw.component")

# The model's Fw.CmdResponse and Fw.ParamValid constants (a misspelt name fails here).
_CmdResponse = model_enum("Fw.CmdResponse")
CMD_OK, CMD_INVALID_OPCODE, CMD_VALIDATION_ERROR, CMD_FORMAT_ERROR, CMD_EXECUTION_ERROR, \
    CMD_BUSY = (_CmdResponse.OK, _CmdResponse.INVALID_OPCODE, _CmdResponse.VALIDATION_ERROR,
                _CmdResponse.FORMAT_ERROR, _CmdResponse.EXECUTION_ERROR, _CmdResponse.BUSY)

_ParamValid = model_enum("Fw.ParamValid")
PARAM_UNINIT, PARAM_VALID, PARAM_INVALID, PARAM_DEFAULT = (
    _ParamValid.UNINIT, _ParamValid.VALID, _ParamValid.INVALID, _ParamValid.DEFAULT)

# What `idle_until` returns (see Fw/README.md, "Idle rate-group members"): a call of the port
# now may do something; or nothing will until an input arrives. A time in µs between the two
# means "nothing until then, unless an input arrives first".
BUSY = 0
UNTIL_INPUT = math.inf


class PortNotConnected(RuntimeError):
    """An output port was invoked with nothing connected (F Prime asserts here)."""


class QueueFullAssert(RuntimeError):
    """A message arrived at a full queue whose queue-full behaviour is `assert`."""


class MessageQueue:
    """A bounded priority queue of messages (higher priority first, FIFO within one): it never
    holds more than `depth`.

    Queue-full behaviours (FPP): `assert` raises QueueFullAssert, `drop` and `hook` refuse the
    message (the caller runs the hook), `block` suspends the sending thread (Fw/threads.py) until
    the receiver's thread has taken a message out, as F Prime's blocking send does. Waiting
    senders go in one at a time in the order they came; a sender that finds room while others
    wait queues behind them (a thread's messages keep their order), except the receiver's own
    thread, whose follow-on messages (a command it sent itself, a response) take the room its
    handler made: it could never wait for itself. A sender on no thread (a tick, a test's direct
    call) that would have to wait asserts, as does a wait that would close a cycle of threads
    waiting for each other (F Prime would hang).
    """

    def __init__(self, depth: int, name: str = "queue"):
        self.depth = depth
        self.name = name
        self._heap: list = []
        self._order = itertools.count()
        self.high_water = 0
        self.dropped = 0
        self.blocked_puts = 0      # puts that had to wait for room (F Prime: a blocked send)
        self._waiters: collections.deque = collections.deque()
        self.closed = False
        self.on_put: Callable[[], None] | None = None
        # The active component whose thread takes messages out: what a waiting sender
        # depends on (the deadlock check).
        self._fw_blocker = None

    def __len__(self) -> int:
        return len(self._heap)

    @property
    def waiting(self) -> int:
        """Threads waiting for room to put a message."""
        return len(self._waiters)

    def put(self, priority: int, message: tuple, queue_full: str, port: str = "?") -> bool:
        """Queues the message; False if it was dropped (`drop`, `hook`, a closed queue)."""
        heap = self._heap
        if len(heap) < self.depth and not (self._waiters and queue_full == "block"):
            heapq.heappush(heap, (-priority, next(self._order), message))
            if len(heap) > self.high_water:
                self.high_water = len(heap)
            if self.on_put:
                self.on_put()
            return True
        if queue_full == "block":
            return self._put_blocking(priority, message, port)
        if queue_full in ("drop", "hook"):
            self.dropped += 1
            return False
        raise QueueFullAssert(f"{self.name}: queue full (depth {self.depth}) at port {port} "
                              f"(queue-full behaviour `assert`)")

    def _put_blocking(self, priority: int, message: tuple, port: str) -> bool:
        loop = current_loop()
        runtime = loop.runtime if loop is not None else None
        own = runtime is not None and runtime._running is self._fw_blocker is not None
        room = len(self._heap) < self.depth
        if self.closed:
            return False
        if room and (loop is None or own):
            return self._push(priority, message)   # the waiters are others': no reason to wait
        where = f"{self.name}: queue full (depth {self.depth}) at `block` port {port}"
        if loop is None or not runtime.may_wait:
            raise QueueFullAssert(f"{where}: the caller is on no thread of the simulation "
                                  f"and cannot wait (send from an active component, a timer or "
                                  f"Runtime.thread)")
        if own or would_deadlock(runtime, self):
            who = runtime._running.name + " thread" if runtime._running is not None else "a thread"
            raise QueueFullAssert(f"{where}: {who} waiting here would deadlock "
                                  f"(it is, or waits for, the thread that empties this queue)")
        self.blocked_puts += 1
        ticket = [loop, None]
        self._waiters.append(ticket)
        try:
            while not self.closed and (self._waiters[0] is not ticket
                                       or len(self._heap) >= self.depth):
                ticket[1] = runtime.event()
                wait_here(runtime, self, ticket[1])
        except BaseException:   # its thread was powered off: the next one may go in
            self._waiters.remove(ticket)
            self._wake_next()
            raise
        self._waiters.remove(ticket)
        # Whatever the others did meanwhile (a tick, a rate group asking), this thread's
        # components now go on: the rate groups that skip idle cycles must look again.
        if runtime._ticker is not None:
            runtime._ticker.wake_all()
        if self.closed:
            return False
        return self._push(priority, message)

    def _push(self, priority: int, message: tuple) -> bool:
        heapq.heappush(self._heap, (-priority, next(self._order), message))
        self.high_water = max(self.high_water, len(self._heap))
        if self.on_put:
            self.on_put()
        self._wake_next()
        return True

    def _wake_next(self) -> None:
        """The first waiting sender may go in if there is room (or the queue closed)."""
        if self._waiters and (self.closed or len(self._heap) < self.depth):
            event = self._waiters[0][1]
            if event is not None and not event.triggered:
                event.succeed()

    def get(self) -> tuple | None:
        if not self._heap:
            return None
        message = heapq.heappop(self._heap)[2]
        if self._waiters:
            self._wake_next()
        return message

    def close(self) -> None:
        """The receiver was powered off: waiting senders go on, their messages lost with it."""
        self.closed = True
        for _, event in self._waiters:
            if event is not None and not event.triggered:
                event.succeed()


class ComponentBase:
    """Machinery shared by every generated component base."""

    SPEC: ComponentSpec
    DEFAULT_QUEUE_DEPTH = 10

    def __init__(self, name: str, base_id: int = 0, queue_depth: int | None = None):
        self.name = name
        self.base_id = base_id
        self.runtime = None
        self._out: dict[str, list[Callable | None]] = {
            p.name: [None] * p.size for p in self.SPEC.ports.values() if p.direction == "output"}
        # A guarded port's mutex: the thread (greenlet) inside one, and who waits for it.
        self._guard_owner = None
        self._guard_waiters: collections.deque | None = None
        self.queue = (MessageQueue(queue_depth or self.DEFAULT_QUEUE_DEPTH, name)
                      if self.SPEC.kind != "passive" else None)
        self._blocked_in: Loop | None = None   # the loop its thread waits in, inside a call
        self._tlm_last: dict[int, bytes] = {}
        # The last value written to each "update on change" channel as given, when it is an
        # int or a str: equal ones serialize the same, so a repeat costs one comparison.
        self._tlm_last_value: dict[int, int | str] = {}
        self._throttle: dict[int, list] = {}
        self._params: dict[int, list] = {pid: [p.default, PARAM_UNINIT]
                                         for pid, p in self.SPEC.params.items()}
        self._thread_wakeup = None
        self.halted = False
        # Who to wake (Fw.ticks.Waker: a rate group's clock) when an input reaches this
        # component: rate groups skipping cycles on its word. None until one asks.
        self._idle_watchers: set | None = None
        # Special ports by role, looked up on every event and telemetry write.
        self._roles = {p.role: p.name for p in self.SPEC.ports.values() if p.role}
        # F Prime's hooks are pure virtual: a missing one is a build error there, here an
        # error at construction rather than a silent drop at the first overflow.
        missing = [h for h in overflow_hooks(self.SPEC)
                   if getattr(type(self), h, None) is None
                   or getattr(getattr(type(self), h), "__isabstractmethod__", False)]
        if missing:
            raise TypeError(f"{type(self).__name__} ({self.SPEC.qualified_name}) declares "
                            f"queue-full `hook` but does not implement {', '.join(missing)}")

    # ------------------------------------------------------------------ wiring
    def set_output(self, port: str, num: int, target: Callable) -> None:
        if port not in self._out:
            raise KeyError(f"{self.name} has no output port {port}")
        if not 0 <= num < len(self._out[port]):
            raise IndexError(f"{self.name}.{port} has no port number {num}")
        self._out[port][num] = target

    def input_entry(self, port: str, num: int) -> Callable:
        """The callable an upstream output port invokes for (port, num)."""
        spec = self.SPEC.ports.get(port)
        if spec is None or spec.direction != "input":
            raise KeyError(f"{self.name} has no input port {port}")
        if not 0 <= num < spec.size:
            raise IndexError(f"{self.name}.{port} has no port number {num}")
        entry = getattr(self, f"{port}_handlerBase")

        def call(*args):
            return None if self.halted else entry(num, *args)
        # Who is behind the connection: a rate group asks it whether the call would do anything.
        call.fw_target = (self, port, num)
        return call

    def _call_out(self, port: str, num: int, *args):
        if self.halted:
            return None
        targets = self._out[port]
        if not 0 <= num < len(targets):
            raise IndexError(f"{self.name}.{port}: no port number {num}")
        target = targets[num]
        if target is None:
            raise PortNotConnected(f"{self.name}.{port}[{num}] is not connected")
        return target(*args)

    def _is_connected(self, port: str, num: int) -> bool:
        targets = self._out.get(port, [])
        return 0 <= num < len(targets) and targets[num] is not None

    # ------------------------------------------------------- idle declarations
    def idle_until(self, port: str) -> float:
        """Until when a call of the Sched-style input `port` would do nothing: the declaration
        that lets rate groups skip this component's idle cycles (Fw/README.md).

        Return `BUSY` (the default: called on every cycle, exactly as F Prime does), a
        virtual time in µs (calls before it do nothing: a timeout, a wait), or `UNTIL_INPUT`
        (nothing until something arrives). "Nothing" means no output, no event, no telemetry
        that would change, and no state change. Any input of the component (a port call, a
        command, an internal port, a timer whose callback is one of its methods) asks again;
        a change that arrives by any other way must call `idle_changed()`.
        """
        return BUSY

    def idle_changed(self) -> None:
        """Tells the rate groups that consulted `idle_until` to ask again from now."""
        if self._idle_watchers:
            self._idle_notify()

    def _idle_notify(self) -> None:
        # One wake is enough: the woken clock asks again at the rate group's next cycle (and
        # every tick after a real one), which registers whoever it consults afresh. Until
        # then further inputs cost one attribute test.
        watchers, self._idle_watchers = self._idle_watchers, None
        for waker in watchers:
            waker.wake()

    def output_idle_until(self, port: str, num: int = 0) -> float:
        """`idle_until` of the component connected to my output port (BUSY if it cannot say:
        nothing connected is UNTIL_INPUT, a tap or a test harness is BUSY)."""
        target = self._out[port][num]
        if target is None:
            return UNTIL_INPUT
        behind = getattr(target, "fw_target", None)
        if behind is None:
            return BUSY
        component, in_port, _ = behind
        return component.sched_idle_until(in_port)

    def sched_idle_until(self, port: str) -> float:
        """What a caller (a rate group) asks: `idle_until(port)`, BUSY while messages wait in
        the queue; the asking clock is woken by this component's next input."""
        if self.halted:
            return UNTIL_INPUT
        runtime = self.runtime
        waker = runtime._ticker.consulting if runtime is not None and runtime._ticker else None
        if waker is not None:
            if self._idle_watchers is None:
                self._idle_watchers = set()
            self._idle_watchers.add(waker)
        if self.queue is not None and len(self.queue):
            return BUSY
        if self._blocked_in is not None:
            return BUSY   # its thread waits inside a call: it goes on when that returns
        return self.idle_until(port)

    def tlm_unchanged(self, channel: str, value) -> bool:
        """True if `tlmWrite_<channel>(value)` would send nothing now: an "update on change"
        channel already holding that value (for idle declarations)."""
        spec = self._channels_by_name()[channel]
        return spec.on_change and self._tlm_last.get(spec.id) == spec.codec.serialize(value)

    @classmethod
    def _channels_by_name(cls) -> dict:
        names = cls.__dict__.get("_channel_names")
        if names is None:
            names = {c.name: c for c in cls.SPEC.channels.values()}
            cls._channel_names = names
        return names

    # ----------------------------------------------------------------- running
    def start(self, runtime) -> None:
        """Starts the component's thread (active) in the runtime's scheduler."""
        self.runtime = runtime
        if self.SPEC.kind == "active":
            self._thread_wakeup = runtime.event()
            self.queue.on_put = self._wake
            self.queue._fw_blocker = self
            runtime.process(self._thread())

    def _wake(self) -> None:
        if self._thread_wakeup is not None and not self._thread_wakeup.triggered:
            self._thread_wakeup.succeed()

    def halt(self) -> None:
        """Power off: the component neither runs nor sends again (its deployment was stopped)."""
        self.halted = True
        if self.queue is not None:
            self.queue.close()          # senders waiting for room go on; their messages are lost
        loop = self._blocked_in
        if loop is not None:            # its thread waits inside a call: unwound, never resumed
            loop.halted = True
            if not loop.waiting_event.triggered:
                loop.waiting_event.succeed()
        self._wake()

    def preamble(self) -> None:
        """Runs once at start: on an active component's thread before its first message (as
        F Prime's task entry does); a passive or queued component's right after the tasks
        start. Override it for start-up work."""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        own = cls.__dict__.get("preamble")
        if own is not None and not getattr(own, "_fw_once", False):
            # A preamble runs once: a test rig that called it before starting the thread
            # (as a deployment's start used to) must not have it run again on the thread.
            def preamble(self, _own=own):
                self._preamble_ran = True
                return _own(self)
            preamble._fw_once = True
            preamble.__doc__ = own.__doc__
            cls.preamble = preamble

    def _thread(self):
        """The component's thread (a SimPy process). While it runs a message it is the
        runtime's `_running` thread: a handler that waits inside a port call (a full `block`
        queue) suspends it there (Fw/threads.py)."""
        runtime = self.runtime
        try:
            if not self.halted and not getattr(self, "_preamble_ran", False):
                runtime._running = self
                try:
                    runtime.guarded(f"{self.name}.preamble", self.preamble)
                finally:
                    runtime._running = None
            while not self.halted:
                if not len(self.queue):
                    self._thread_wakeup = runtime.event()
                    yield self._thread_wakeup
                    continue
                runtime._running = self
                try:
                    runtime.guarded(self.name, self.dispatch_one)
                finally:
                    runtime._running = None
                if len(self.queue):
                    # More to do: the other threads of this instant run first, as an OS would
                    # interleave them, so a burst here cannot overrun the queues it feeds (the
                    # event manager's) before they get a turn.
                    yield runtime.timeout(0)
        except ThreadHalted:
            return   # powered off while waiting inside a call

    def dispatch_one(self) -> bool:
        """Handles one queued message; False if the queue was empty."""
        if self.halted:
            return False
        message = self.queue.get()
        if message is None:
            return False
        kind = message[0]
        if kind == "port":
            _, port, num, args = message
            getattr(self, f"{port}_handler")(num, *args)
        elif kind == "internal":
            _, port, args = message
            getattr(self, f"{port}_internalInterfaceHandler")(*args)
        else:
            _, command, op_code, cmd_seq, args = message
            self._run_command(command, op_code, cmd_seq, args)
        return True

    def dispatch_all(self) -> int:
        count = 0
        while self.dispatch_one():
            count += 1
        return count

    def _enqueue(self, port: PortSpec | CommandSpec, message: tuple) -> None:
        ok = self.queue.put(port.priority, message, port.queue_full, port.name)
        if not ok and port.queue_full == "hook":
            # F Prime's hooks: <port>_overflowHook(portNum, *args), an internal port's
            # <port>_overflowHook(*args), <CMD>_cmdOverflowHook(opCode, cmdSeq).
            if message[0] == "port":
                getattr(self, f"{port.name}_overflowHook")(message[2], *message[3])
            elif message[0] == "internal":
                getattr(self, f"{port.name}_overflowHook")(*message[2])
            else:
                getattr(self, f"{port.name}_cmdOverflowHook")(message[2], message[3])
        elif not ok:
            log.warning("%s: queue full, dropped a message for %s", self.name, port.name)

    # ----------------------------------------------------------- guarded ports
    def _guarded(self, fn: Callable, *args):
        """fn(*args) holding this component's mutex (a guarded port or command)."""
        me = getcurrent()
        owner = self._guard_owner
        if owner is me:
            return fn(*args)
        if owner is not None or self._guard_waiters:
            self._guard_enter(me)
        self._guard_owner = me
        try:
            return fn(*args)
        finally:
            self._guard_owner = None
            if self._guard_waiters:
                self._guard_wake()

    @property
    def _fw_blocker(self):
        """Who a thread waiting for my mutex waits for (the deadlock check)."""
        return self._guard_owner

    def _guard_enter(self, me) -> None:
        """Another thread is inside one of my guarded ports (it waits in there): wait, in
        order, until it leaves, as for F Prime's mutex."""
        runtime = self.runtime
        can_wait = isinstance(me, Loop) and runtime is not None and runtime.may_wait
        if not can_wait and self._guard_owner is None:
            return   # only threads about to go in wait: no reason for this caller to
        where = (f"{self.name}: a guarded port is held by "
                 f"{getattr(self._guard_owner, 'name', 'a caller on no thread')}")
        if not can_wait:
            raise CannotWait(f"{where}; the caller is on no thread of the simulation and "
                             f"cannot wait for it")
        if would_deadlock(runtime, self):
            raise CannotWait(f"{where}; waiting for it would deadlock")
        if self._guard_waiters is None:
            self._guard_waiters = collections.deque()
        waiters = self._guard_waiters
        ticket = [me, None]
        waiters.append(ticket)
        try:
            while self._guard_owner is not None or waiters[0] is not ticket:
                ticket[1] = runtime.event()
                wait_here(runtime, self, ticket[1])
        except BaseException:
            waiters.remove(ticket)
            self._guard_wake()
            raise
        waiters.remove(ticket)
        if runtime._ticker is not None:
            runtime._ticker.wake_all()   # it goes on: rate groups look again (see MessageQueue)

    def _guard_wake(self) -> None:
        waiters = self._guard_waiters
        if waiters and self._guard_owner is None:
            event = waiters[0][1]
            if event is not None and not event.triggered:
                event.succeed()

    # ---------------------------------------------------------------- commands
    def _cmd_in(self, num: int, op_code: int, cmd_seq: int, args: bytes) -> None:
        if self._idle_watchers:
            self._idle_notify()
        command = self.SPEC.commands.get(op_code - self.base_id)
        if command is None:
            self.unhandledCommand(op_code, cmd_seq, bytes(args))
            return
        if command.kind == "async":
            self._enqueue(command, ("cmd", command, op_code, cmd_seq, bytes(args)))
        elif command.kind == "guarded":
            self._guarded(self._run_command, command, op_code, cmd_seq, args)
        else:
            self._run_command(command, op_code, cmd_seq, args)

    def _run_command(self, command: CommandSpec, op_code: int, cmd_seq: int, args: bytes) -> None:
        try:
            values = deserialize_args(command.args, args, command.name)
        except SerializationError as error:
            log.warning("%s: %s", self.name, error)
            self.cmdResponse_out(op_code, cmd_seq, CMD_FORMAT_ERROR)
            return
        if command.param is not None:
            self._param_command(command, op_code, cmd_seq, values)
            return
        handler = getattr(self, f"{command.name}_cmdHandler")
        if self.runtime is None or not self.runtime.keep_running:
            handler(op_code, cmd_seq, *values)
            return
        try:
            handler(op_code, cmd_seq, *values)
        except Exception as error:  # noqa: BLE001 - a live deployment answers and runs on
            self.runtime.faults.append((f"{self.name}.{command.name}", error))
            log.exception("%s: %s failed", self.name, command.name)
            self.cmdResponse_out(op_code, cmd_seq, CMD_EXECUTION_ERROR)

    def send_command(self, op_code: int, cmd_seq: int, *values) -> None:
        """Runs a command with Python values (validated against the model), as a sequence would."""
        command = self.SPEC.commands.get(op_code - self.base_id)
        if command is None:
            raise KeyError(f"{self.name}: no opcode 0x{op_code:x}")
        args = serialize_args(command.args, values, command.name)
        self._cmd_in(0, op_code, cmd_seq, args)

    def unhandledCommand(self, opCode: int, cmdSeq: int, args: bytes) -> None:
        """An opcode this component does not define arrived. A relay (hub) overrides this."""
        self.cmdResponse_out(opCode, cmdSeq, CMD_INVALID_OPCODE)

    def cmdResponse_out(self, opCode: int, cmdSeq: int, response: str) -> None:
        port = self.SPEC.special_port("cmd_resp")
        self._call_out(port.name, 0, opCode, cmdSeq, response)

    def regCommands(self) -> None:
        port = self.SPEC.special_port("cmd_reg")
        if port is None:
            return
        for opcode in self.registeredOpcodes():
            self._call_out(port.name, 0, opcode)

    def registeredOpcodes(self) -> list[int]:
        """The global opcodes regCommands registers (a relay adds the remote deployment's)."""
        return [self.base_id + opcode for opcode in self.SPEC.commands]

    def opcode(self, name: str) -> int:
        """The global opcode of one of this component's commands."""
        for local, command in self.SPEC.commands.items():
            if command.name == name:
                return self.base_id + local
        raise KeyError(f"{self.name} has no command {name}")

    # -------------------------------------------------------------- parameters
    def loadParameters(self) -> None:
        """F Prime's generated loadParameters: each parameter from the database, then one
        `parametersLoaded()` (never `parameterUpdated`, which only a SET command calls).

        A stored value that does not decode, or any status but VALID, gives DEFAULT and the
        model's default if the model has one; without a default a corrupt value is INVALID
        and any other status is kept as the database returned it (the value unchanged)."""
        port = self.SPEC.special_port("prm_get")
        if port is None:
            return
        for pid, param in self.SPEC.params.items():
            valid, data = self._call_out(port.name, 0, self.base_id + pid)
            entry = self._params[pid]
            if valid == PARAM_VALID:
                try:
                    value, end = param.codec.deserialize(data, 0, param.name)
                    if end != len(data):
                        raise SerializationError(f"{param.name}: trailing bytes")
                    entry[:] = [value, PARAM_VALID]
                    continue
                except SerializationError as error:
                    log.warning("%s: stored parameter %s is corrupt: %s", self.name, param.name, error)
                    valid = PARAM_INVALID
            if param.has_default:
                entry[:] = [param.default, PARAM_DEFAULT]
            else:
                entry[1] = valid
        self.parametersLoaded()

    def _param_command(self, command: CommandSpec, op_code: int, cmd_seq: int, values) -> None:
        param = command.param
        if command.param_action == "set":
            self._params[param.id][:] = [values[0], PARAM_VALID]
            self.parameterUpdated(self.base_id + param.id)
            self.cmdResponse_out(op_code, cmd_seq, CMD_OK)
            return
        port = self.SPEC.special_port("prm_set")
        if port is None or not self._is_connected(port.name, 0):
            self.cmdResponse_out(op_code, cmd_seq, CMD_EXECUTION_ERROR)
            return
        value = self._params[param.id][0]
        self._call_out(port.name, 0, self.base_id + param.id, param.codec.serialize(value))
        self.cmdResponse_out(op_code, cmd_seq, CMD_OK)

    def parameterUpdated(self, id: int) -> None:
        """Called after a parameter changed (override to react)."""

    def parametersLoaded(self) -> None:
        """Called after loadParameters (override to react)."""

    # ------------------------------------------------------------ time, events
    def _special(self, role: str):
        """The target connected to a special output port (port 0), or None."""
        name = self._roles.get(role)
        if name is None or self.halted:
            return None
        return self._out[name][0]

    def getTime(self) -> Time:
        target = self._special("time")
        return (target() if target is not None else None) or Time()

    def _log(self, event: EventSpec, values: tuple) -> None:
        time = self.getTime()
        if event.throttle is not None and self._throttled(event, time):
            return
        if event.strings:
            values = list(values)
            for index, size in event.strings:
                if index < len(values) and isinstance(values[index], str):
                    values[index] = truncate_utf8(values[index], size)
        args = serialize_args(event.args, values, event.name)
        event_id = self.base_id + event.id
        target = self._special("log")
        if target is not None:
            target(event_id, time, event.severity, args)
        target = self._special("log_text")
        if target is not None:
            target(event_id, time, event.severity,
                   format_event(event.format, event.args, list(values)))

    def _throttled(self, event: EventSpec, time: Time) -> bool:
        """The FPP generator's throttle: once `throttle` events went out, the next ones are
        dropped; with `every`, the count starts again only when the limit was reached and the
        interval since the first event of the window has passed (the window never slides
        while under the limit)."""
        state = self._throttle.setdefault(event.id, [0, 0])
        now = time.microseconds
        if state[0] >= event.throttle:
            if event.throttle_every_us is None or now - state[1] < event.throttle_every_us:
                return True
            state[0] = 0
        if state[0] == 0:
            state[1] = now
        state[0] += 1
        return False

    def _throttle_clear(self, event: EventSpec) -> None:
        self._throttle.pop(event.id, None)

    # --------------------------------------------------------------- telemetry
    def _tlm_write(self, channel, value, time: Time | None) -> None:
        if channel.on_change:
            kind = type(value)
            if kind is int or kind is str:   # not float: 0.0 == -0.0, yet they serialize apart
                previous = self._tlm_last_value.get(channel.id)
                if type(previous) is kind and previous == value:
                    return
        data = channel.codec.serialize(value, channel.name)
        last = self._tlm_last
        if channel.on_change:
            if last.get(channel.id) == data:
                return
            self._tlm_last_value[channel.id] = value
        last[channel.id] = data
        target = self._special("tlm")
        if target is not None:
            target(self.base_id + channel.id, time or self.getTime(), data)


def _make_output(port: PortSpec):
    name = port.name

    def out(self, portNum: int, *args):
        # _call_out, inlined: output ports are the framework's hottest path.
        if self.halted:
            return None
        targets = self._out[name]
        if not 0 <= portNum < len(targets):
            raise IndexError(f"{self.name}.{name}: no port number {portNum}")
        target = targets[portNum]
        if target is None:
            raise PortNotConnected(f"{self.name}.{name}[{portNum}] is not connected")
        return target(*args)
    out.__name__ = f"{port.name}_out"
    out.__doc__ = f"Invokes output port {port.name} ({port.port_type})."
    return out


def _make_input(port: PortSpec):
    name = port.name
    handler_name = f"{name}_handler"
    if port.role == "cmd_in":
        def entry(self, portNum: int, opCode: int, cmdSeq: int, args: bytes):
            self._cmd_in(portNum, opCode, cmdSeq, args)
    elif port.kind == "async":
        def entry(self, portNum: int, *args):
            if self._idle_watchers:
                self._idle_notify()
            self._enqueue(port, ("port", name, portNum, args))
    elif port.kind == "guarded":
        def entry(self, portNum: int, *args):
            # ComponentBase._guarded, inlined: guarded ports carry the telemetry.
            if self._idle_watchers:
                self._idle_notify()
            me = getcurrent()
            owner = self._guard_owner
            if owner is me:
                return getattr(self, handler_name)(portNum, *args)
            if owner is not None or self._guard_waiters:
                self._guard_enter(me)
            self._guard_owner = me
            try:
                return getattr(self, handler_name)(portNum, *args)
            finally:
                self._guard_owner = None
                if self._guard_waiters:
                    self._guard_wake()
    else:
        def entry(self, portNum: int, *args):
            if self._idle_watchers:
                self._idle_notify()
            return getattr(self, handler_name)(portNum, *args)
    entry.__name__ = f"{name}_handlerBase"
    return entry


def _make_internal(port: PortSpec):
    def invoke(self, *args):
        if self._idle_watchers:
            self._idle_notify()
        self._enqueue(port, ("internal", port.name, args))
    invoke.__name__ = f"{port.name}_internalInterfaceInvoke"
    return invoke


def overflow_hooks(spec: ComponentSpec) -> list[str]:
    """The overflow hooks the model's `hook` queue-full behaviours ask for (F Prime's names)."""
    hooks = [f"{p.name}_overflowHook" for p in spec.ports.values()
             if p.queue_full == "hook" and p.direction in ("input", "internal") and p.kind == "async"]
    hooks += [f"{c.name}_cmdOverflowHook" for c in spec.commands.values()
              if c.kind == "async" and c.queue_full == "hook"]
    return hooks


def _missing(name: str, what: str):
    def handler(self, *args):
        raise NotImplementedError(f"{type(self).__name__} does not implement {what} {name}")
    handler.__name__ = name
    handler.__isabstractmethod__ = True
    return handler


def _make_log(event: EventSpec):
    def log_event(self, *args):
        self._log(event, args)
    log_event.__name__ = f"log_{event.severity}_{event.name}"
    log_event.__doc__ = f'Emits event {event.name}: "{event.format}".'

    def clear(self):
        self._throttle_clear(event)
    clear.__name__ = f"log_{event.severity}_{event.name}_ThrottleClear"
    return log_event, clear


def _make_tlm(channel):
    def write(self, value, time: Time | None = None):
        self._tlm_write(channel, value, time)
    write.__name__ = f"tlmWrite_{channel.name}"
    return write


def _make_param_get(param):
    def get(self):
        value, valid = self._params[param.id]
        return value, valid
    get.__name__ = f"paramGet_{param.name}"
    return get


_BASES: dict[str, type] = {}


def component_base(qualified_name: str, model=None) -> type:
    """The generated base class of an FPP component (built from the model once).

    The model defaults to the project's; tests may pass a model of their own.
    """
    spec = spec_for(qualified_name) if model is None else build_spec(model, qualified_name)
    key = f"{qualified_name}@{id(spec)}"
    if key in _BASES:
        return _BASES[key]
    ns: dict[str, Any] = {"SPEC": spec, "__doc__": f"Generated base of {qualified_name}."}
    for port in spec.ports.values():
        if port.direction == "internal":
            ns[f"{port.name}_internalInterfaceInvoke"] = _make_internal(port)
            ns[f"{port.name}_internalInterfaceHandler"] = _missing(
                f"{port.name}_internalInterfaceHandler", "internal port handler")
            continue
        if port.direction == "output":
            if port.role is None:
                ns[f"{port.name}_out"] = _make_output(port)
            ns[f"isConnected_{port.name}_OutputPort"] = (
                lambda self, portNum, _p=port.name: self._is_connected(_p, portNum))
            ns[f"getNum_{port.name}_OutputPorts"] = (lambda self, _n=port.size: _n)
        else:
            ns[f"{port.name}_handlerBase"] = _make_input(port)
            if port.role is None:
                ns[f"{port.name}_handler"] = _missing(f"{port.name}_handler", "input port handler")
            ns[f"getNum_{port.name}_InputPorts"] = (lambda self, _n=port.size: _n)
    for command in spec.commands.values():
        if command.param is None:
            ns[f"{command.name}_cmdHandler"] = _missing(f"{command.name}_cmdHandler", "command handler")
    for hook in overflow_hooks(spec):
        ns[hook] = _missing(hook, "overflow hook")
    for event in spec.events.values():
        log_event, clear = _make_log(event)
        ns[log_event.__name__] = log_event
        ns[clear.__name__] = clear
    for channel in spec.channels.values():
        ns[f"tlmWrite_{channel.name}"] = _make_tlm(channel)
    for param in spec.params.values():
        ns[f"paramGet_{param.name}"] = _make_param_get(param)
    cls = type(f"{spec.name}ComponentBase", (ComponentBase,), ns)
    _BASES[key] = cls
    return cls


def unimplemented(cls: type) -> list[str]:
    """The generated handlers an implementation class leaves unimplemented."""
    missing = []
    for name in dir(cls):
        attr = getattr(cls, name, None)
        if callable(attr) and getattr(attr, "__isabstractmethod__", False):
            missing.append(name)
    return missing
