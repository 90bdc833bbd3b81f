"""Tester-based unit tests of Svc.FprimeRouter."""
from Fw.packets import apid, build_command, descriptor_codec
from Fw.tester import tester_for
from Svc.FprimeRouter.FprimeRouter import FprimeRouter


def packet(name, body=b"\x00" * 4):
    return descriptor_codec().serialize(apid(name)) + body


def test_routes_commands_and_files():
    t = tester_for(FprimeRouter("router", 0xB00))
    cmd = build_command(0x100, b"")
    t.invoke_to_dataIn(0, cmd, 0)
    t.invoke_to_dataIn(0, packet("FW_PACKET_FILE"), 0)
    t.assert_from_commandOut(0, cmd, 0)
    t.assert_from_fileOut_size(1)
    t.assert_tlm_PacketsRouted(1, 2)


def test_handshake_is_ignored_silently():
    t = tester_for(FprimeRouter("router"))
    t.invoke_to_dataIn(0, packet("FW_PACKET_HAND"), 0)
    t.assert_events_size(0)
    t.assert_from_commandOut_size(0)


def test_unknown_or_short_packets_are_dropped_with_event():
    t = tester_for(FprimeRouter("router"))
    t.invoke_to_dataIn(0, packet("FW_PACKET_LOG"), 0)
    t.invoke_to_dataIn(0, b"\x01", 0)
    t.assert_events_PacketDropped(0, apid("FW_PACKET_LOG"), 6)
    t.assert_events_PacketDropped(1, 0, 1)


def test_unconnected_route_drops():
    router = FprimeRouter("router")
    t = tester_for(router)
    router._out["fileOut"][0] = None
    t.invoke_to_dataIn(0, packet("FW_PACKET_FILE"), 0)
    t.assert_events_PacketDropped_size(1)
