"""Two SerialHub Testers joined back to back by a byte pipe."""
import pytest

from Fw.component import BUSY
from Fw.packets import build_command, build_event
from Fw.runtime import seconds
from Fw.tester import tester_for
from Fw.time import Time
from Svc.SerialHub.protocol import frame
from Svc.SerialHub.SerialHub import SerialHub, remote_opcodes
from Svc.SerialHub import protocol


class Pair:
    def __init__(self, remote="Rce"):
        self.a = tester_for(SerialHub("hubA", 0x1100))
        self.b = tester_for(SerialHub("hubB", 0x2100))
        self.a.component.configure(remote=remote, command_timeout_s=5)
        self.a.use_runtime_time = True
        for t in (self.a, self.b):
            t.port_returns["uartSend"] = "SEND_OK"

    def wire(self, src, dst):
        """Moves what src wrote to its link into dst."""
        calls = src.from_port.pop("uartSend", [])
        for call in calls:
            dst.invoke_to_uartRecv(0, call[1])
        return len(calls)


@pytest.fixture
def pair():
    return Pair()


def test_packets_cross_unchanged_by_port(pair):
    event = build_event(0x123, Time(5, 6), b"\x01\x02")
    pair.a.invoke_to_packetIn(0, event, 0)
    pair.a.invoke_to_packetIn(1, b"\x00\x03file-packet", 0)
    pair.wire(pair.a, pair.b)
    pair.b.assert_from_packetOut(0, event, 0)
    assert pair.b.from_port["packetOut"][1][0] == 1
    # The counters go down from the rate group's call, once per change.
    assert pair.b.tlm_named("MessagesReceived") == []
    assert pair.b.component.idle_until("run") == BUSY
    pair.b.invoke_to_run(0, 0)
    pair.b.assert_tlm_MessagesReceived(0, 2)
    pair.b.invoke_to_run(0, 0)
    pair.b.assert_tlm_MessagesReceived_size(1)


def test_commands_are_relayed_and_completed(pair):
    opcodes = remote_opcodes("Rce")
    assert sorted(pair.a.component.registeredOpcodes()) == opcodes
    op = opcodes[2]
    pair.a.sendRawCmd(op, 77, b"\x00\x02hi")
    pair.wire(pair.a, pair.b)
    pair.b.assert_from_cmdOut(0, build_command(op, b"\x00\x02hi"), 77)
    pair.b.invoke_to_cmdStatusIn(0, op, 77, "OK")
    pair.wire(pair.b, pair.a)
    pair.a.assert_cmd_response(0, op, 77, "OK")
    pair.a.assert_tlm_CommandsRelayed(0, 1)


def test_hub_without_remote_refuses_unknown_opcodes():
    t = tester_for(SerialHub("hub"))
    t.sendRawCmd(0x4242, 1, b"")
    t.assert_cmd_response(0, 0x4242, 1, "INVALID_OPCODE")


def test_relayed_command_times_out(pair):
    op = remote_opcodes("Rce")[0]
    pair.a.sendRawCmd(op, 3, b"")
    pair.a.runtime.run_for(seconds(6))
    pair.a.invoke_to_run(0, 0)
    pair.a.assert_events_RemoteCommandTimeout(0, op, 5)
    pair.a.assert_cmd_response(0, op, 3, "EXECUTION_ERROR")
    # A late answer is reported, not delivered twice.
    pair.wire(pair.a, pair.b)
    pair.b.invoke_to_cmdStatusIn(0, op, 3, "OK")
    pair.wire(pair.b, pair.a)
    pair.a.assert_cmd_response_size(1)
    pair.a.assert_events_MessageDropped_size(1)


def test_back_pressure_keeps_order_and_loses_nothing(pair):
    pair.a.port_returns["uartSend"] = "SEND_RETRY"
    for i in range(5):
        pair.a.invoke_to_packetIn(0, bytes([0, 1, i]), 0)
    assert len(pair.a.from_port["uartSend"]) == 1      # tried once, then waits for ready
    pair.a.from_port.pop("uartSend")
    pair.a.invoke_to_run(0, 0)
    assert pair.a.tlm_named("Backlog")[-1].value > 0
    pair.a.port_returns["uartSend"] = "SEND_OK"
    pair.a.invoke_to_uartReady(0)
    pair.wire(pair.a, pair.b)
    assert [c[1] for c in pair.b.from_port["packetOut"]] == [bytes([0, 1, i]) for i in range(5)]
    pair.a.invoke_to_run(0, 0)
    assert pair.a.tlm_named("Backlog")[-1].value == 0


def test_backlog_overflow_drops_with_event(pair):
    pair.a.component.configure(remote="Rce", backlog_limit=100)
    pair.a.port_returns["uartSend"] = "SEND_RETRY"
    pair.a.invoke_to_packetIn(0, b"\x00\x01" + b"x" * 60, 0)
    pair.a.invoke_to_packetIn(0, b"\x00\x01" + b"y" * 60, 0)
    pair.a.assert_events_BacklogOverflow_size(1)


def test_corrupted_and_garbage_bytes_are_dropped_then_link_recovers(pair):
    good = frame(protocol.encode(protocol.Message(protocol.PACKET, payload=b"\x00\x01ok", port=0)))
    bad = bytearray(good)
    bad[-1] ^= 1
    pair.b.invoke_to_uartRecv(0, b"noise" + bytes(bad) + good)
    assert [c[1] for c in pair.b.from_port["packetOut"]] == [b"\x00\x01ok"]
    assert pair.b.events_named("MessageDropped")


def test_undecodable_message_and_unknown_route(pair):
    pair.b.invoke_to_uartRecv(0, frame(b"\x09junk"))
    pair.b.invoke_to_uartRecv(0, frame(protocol.encode(protocol.Message(protocol.PACKET, payload=b"p", port=7))))
    texts = [e.args[0] for e in pair.b.events_named("MessageDropped")]
    assert any("unknown hub message kind 9" in t for t in texts)
    assert any("no packet route 7" in t for t in texts)


def test_send_error_is_reported(pair):
    pair.a.port_returns["uartSend"] = "SEND_ERROR"
    pair.a.invoke_to_packetIn(0, b"\x00\x01x", 0)
    pair.a.assert_events_SendError_size(1)


def test_link_loss_is_reported(pair):
    pair.b.invoke_to_uartLost(0, 100, 42)
    pair.b.assert_events_LinkDataLost(0, 42)
