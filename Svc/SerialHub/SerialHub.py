"""Svc.SerialHub: F Prime's hub pattern over a byte link with back-pressure.

On the commanding side (the RCE) the hub registers the other deployment's opcodes with the
local dispatcher, so ground commands for the HBS are dispatched to the hub, relayed, and
completed when the HBS's dispatcher answers. On the other side (the HBS) relayed commands go
into the local dispatcher and its responses go back. Events, telemetry and file packets cross
in both directions unchanged: their ids are the sending deployment's, disjoint from ours.

A relayed command that the hub reports failed never executes afterwards: one still waiting in
the backlog when its time is up is withdrawn (never sent), and a sent one is timed from the
moment the link driver took it, after which the line has delivered it or lost it; the far
side's deframer delivers every intact frame at once (see protocol.py), even after a loss.
"""
from __future__ import annotations

import collections
from dataclasses import dataclass

import fpp

from Fw.component import BUSY, CMD_EXECUTION_ERROR, UNTIL_INPUT, component_base
from Fw.model import project_model
from Fw.packets import build_command
from Fw.runtime import US_PER_S
from Fw.topology import implementation_class, topology_symbol
from Fw.types import SerializationError
from Svc.SerialHub import protocol
from Svc.SerialHub.protocol import COMMAND, PACKET, RESPONSE, Message

SerialHubComponentBase = component_base("Svc.SerialHub")

DEFAULT_BACKLOG_LIMIT = 4 << 20
# Below this many waiting bytes the hub asks its paced producers for more.
DEFAULT_LOW_WATER = 4096
DEFAULT_COMMAND_TIMEOUT_S = 60


@dataclass
class _Relayed:
    opcode: int
    queued_us: int              # when the hub took it from the dispatcher
    sent_us: int | None = None  # when the link driver took its frame (None: still queued)


@dataclass
class _Frame:
    data: bytes
    cmd_seq: int | None = None  # the relayed command this frame carries, if any


def remote_opcodes(deployment: str) -> list[int]:
    """Every opcode of a deployment's topology, from the FPP model."""
    model = project_model()
    topology = model.analysis.topology_map[topology_symbol(model, deployment)]
    opcodes = []
    for inst in topology.instance_map:
        if isinstance(inst, fpp.InterfaceInstance.Component):
            spec = implementation_class(model, inst.component_symbol).SPEC
            opcodes.extend(inst.base_id + op for op in spec.commands)
    return sorted(opcodes)


class SerialHub(SerialHubComponentBase):
    def __init__(self, name: str, base_id: int = 0, queue_depth: int | None = None):
        super().__init__(name, base_id, queue_depth)
        self.remote: str | None = None
        self.backlog_limit = DEFAULT_BACKLOG_LIMIT
        self.low_water = DEFAULT_LOW_WATER
        self.command_timeout_us = DEFAULT_COMMAND_TIMEOUT_S * US_PER_S
        self._deframer = protocol.Deframer(on_problem=self._link_problem)
        self._backlog: collections.deque[_Frame] = collections.deque()
        self._backlog_bytes = 0
        self._waiting_ready = False
        self._relayed: dict[int, _Relayed] = {}  # by cmdSeq
        self.sent = 0
        self.received = 0
        self._reported = self._counters()   # what the counters' channels hold
        self.relayed_count = 0

    def configure(self, *, remote: str | None = None, backlog_limit: int | None = None,
                  command_timeout_s: float | None = None, low_water: int | None = None) -> None:
        """remote: the deployment whose commands this hub relays (the commanding side only);
        low_water: backlog bytes under which `credit` asks paced producers for more."""
        self.remote = remote
        if low_water is not None:
            if low_water < 1:
                raise ValueError(f"{self.name}: low_water must be positive")
            self.low_water = int(low_water)
        if backlog_limit is not None:
            if backlog_limit < 1:
                raise ValueError(f"{self.name}: backlog_limit must be positive")
            self.backlog_limit = int(backlog_limit)
        if command_timeout_s is not None:
            if command_timeout_s <= 0:
                raise ValueError(f"{self.name}: command_timeout_s must be positive")
            self.command_timeout_us = int(command_timeout_s * US_PER_S)

    def registeredOpcodes(self) -> list[int]:
        return remote_opcodes(self.remote) if self.remote else []

    # ------------------------------------------------------------ sending
    def _now_us(self) -> int:
        return self.runtime.now_us if self.runtime else 0

    def _send(self, message: Message) -> bool:
        """Queues a message for the link; False (reported) if it was dropped instead."""
        try:
            data = protocol.frame(protocol.encode(message))
        except ValueError as error:
            self.log_WARNING_LO_MessageDropped(str(error))
            return False
        if self._backlog_bytes + len(data) > self.backlog_limit:
            self.log_WARNING_HI_BacklogOverflow(len(data), self._backlog_bytes)
            return False
        cmd_seq = message.cmd_seq if message.kind == COMMAND else None
        self._backlog.append(_Frame(data, cmd_seq))
        self._backlog_bytes += len(data)
        self._drain()
        return True

    def _drain(self) -> None:
        while self._backlog and not self._waiting_ready:
            entry = self._backlog[0]
            status = self.uartSend_out(0, entry.data)
            if status == "SEND_RETRY":
                self._waiting_ready = True
                break
            self._backlog.popleft()
            self._backlog_bytes -= len(entry.data)
            if status == "SEND_ERROR":
                self.log_WARNING_HI_SendError(len(entry.data))
                if entry.cmd_seq is not None:
                    self._fail_relayed(entry.cmd_seq)
                continue
            if entry.cmd_seq is not None and entry.cmd_seq in self._relayed:
                self._relayed[entry.cmd_seq].sent_us = self._now_us()
            self.sent += 1
        self._offer_credit()

    def _offer_credit(self) -> None:
        if self._backlog_bytes >= self.low_water:
            return
        for num in range(self.getNum_credit_OutputPorts()):
            if self.isConnected_credit_OutputPort(num):
                self.credit_out(num, self._backlog_bytes)

    def uartReady_handler(self, portNum: int) -> None:
        self._waiting_ready = False
        self._drain()

    def packetIn_handler(self, portNum: int, data: bytes, context: int) -> None:
        self._send(Message(PACKET, payload=bytes(data), port=portNum))

    # ---------------------------------------------------- relaying commands
    def unhandledCommand(self, opCode: int, cmdSeq: int, args: bytes) -> None:
        if self.remote is None:
            super().unhandledCommand(opCode, cmdSeq, args)
            return
        self._relayed[cmdSeq] = _Relayed(opCode, self._now_us())
        self.relayed_count += 1
        self.tlmWrite_CommandsRelayed(self.relayed_count)
        if not self._send(Message(COMMAND, opCode, cmdSeq, args)):
            self._fail_relayed(cmdSeq)   # never queued: it cannot execute, say so now

    def _fail_relayed(self, cmd_seq: int) -> None:
        pending = self._relayed.pop(cmd_seq, None)
        if pending is not None:
            self.cmdResponse_out(pending.opcode, cmd_seq, CMD_EXECUTION_ERROR)

    def _withdraw(self, cmd_seq: int) -> None:
        """Takes a relayed command's frame out of the backlog: it will never be sent."""
        for entry in self._backlog:
            if entry.cmd_seq == cmd_seq:
                self._backlog.remove(entry)
                self._backlog_bytes -= len(entry.data)
                return

    def cmdStatusIn_handler(self, portNum: int, opCode: int, cmdSeq: int, response: str) -> None:
        # The local dispatcher answers a relayed command: cmdSeq is the context we gave it,
        # the commanding side's own sequence number.
        self._send(Message(RESPONSE, opCode, cmdSeq, response=response))

    def _counters(self) -> tuple:
        return self.sent, self.received, self._backlog_bytes

    def _write_counters(self) -> None:
        # From the rate group, not per message (which would cost more than the message).
        counters = self._counters()
        if counters != self._reported:
            self.tlmWrite_MessagesSent(self.sent)
            self.tlmWrite_MessagesReceived(self.received)
            self.tlmWrite_Backlog(self._backlog_bytes)
            self._reported = counters

    def run_handler(self, portNum: int, context: int) -> None:
        self._write_counters()
        self._offer_credit()  # also starts a paced producer when nothing is flowing
        if not self._relayed or self.runtime is None:
            return
        now = self.runtime.now_us
        timeout_s = self.command_timeout_us // US_PER_S
        for cmd_seq, pending in list(self._relayed.items()):
            if pending.sent_us is None:
                if now - pending.queued_us < self.command_timeout_us:
                    continue
                # Still queued behind other traffic: withdrawn, so it can never run later.
                self._withdraw(cmd_seq)
                self.log_WARNING_HI_RemoteCommandWithdrawn(pending.opcode, timeout_s)
            elif now - pending.sent_us >= self.command_timeout_us:
                # The line delivered or lost its frame long ago: no response means none comes.
                self.log_WARNING_HI_RemoteCommandTimeout(pending.opcode, timeout_s)
            else:
                continue
            del self._relayed[cmd_seq]
            self.cmdResponse_out(pending.opcode, cmd_seq, CMD_EXECUTION_ERROR)

    def idle_until(self, port: str) -> float:
        """run does nothing before the next relayed command can time out, while the paced
        producer it offers credit to has nothing to send (lets rate groups skip idle cycles)."""
        if self._counters() != self._reported:
            return BUSY   # counters to write
        until = UNTIL_INPUT
        if self._relayed:
            # A queued command is withdrawn a timeout after it was queued, a sent one times
            # out a timeout after its frame left.
            until = min(pending.queued_us if pending.sent_us is None else pending.sent_us
                        for pending in self._relayed.values()) + self.command_timeout_us
        if self._backlog_bytes < self.low_water and self.isConnected_credit_OutputPort(0):
            until = min(until, self.output_idle_until("credit", 0))
        return until

    # ------------------------------------------------------------ receiving
    def uartRecv_handler(self, portNum: int, data: bytes) -> None:
        for raw in self._deframer.feed(bytes(data)):
            try:
                message = protocol.decode(raw)
            except SerializationError as error:
                self.log_WARNING_LO_MessageDropped(str(error))
                continue
            self.received += 1
            self._deliver(message)

    def _deliver(self, message: Message) -> None:
        if message.kind == PACKET:
            if message.port >= self.getNum_packetOut_OutputPorts() or \
                    not self.isConnected_packetOut_OutputPort(message.port):
                self.log_WARNING_LO_MessageDropped(f"no packet route {message.port}")
                return
            self.packetOut_out(message.port, message.payload, 0)
        elif message.kind == COMMAND:
            if not self.isConnected_cmdOut_OutputPort(0):
                self.log_WARNING_LO_MessageDropped("relayed command with no local dispatcher")
                return
            self.cmdOut_out(0, build_command(message.opcode, message.payload), message.cmd_seq)
        else:
            pending = self._relayed.pop(message.cmd_seq, None)
            if pending is None:
                self.log_WARNING_LO_MessageDropped(
                    f"response to unknown relayed command 0x{message.opcode:x}")
                return
            self.cmdResponse_out(message.opcode, message.cmd_seq, message.response)

    def uartLost_handler(self, portNum: int, offset: int, size: int) -> None:
        # The received stream has a gap: a frame in progress can never complete. Forgetting
        # it now puts the deframer in step again at the next frame boundary (size 0: the
        # peer's stream restarted, nothing known lost).
        self._deframer.reset()
        if size:
            self.log_WARNING_HI_LinkDataLost(size)

    def _link_problem(self, problem) -> None:
        self.log_WARNING_LO_MessageDropped(f"{problem.reason}: {problem.detail}")
