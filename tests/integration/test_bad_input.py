"""Bad command packets sent through the real GDS: each is answered, and the next command works.

The packets are built from the dictionary the GDS loaded (opcodes are looked up, never written).
"""
import struct

from Fw.packets import build_command
from tests.integration.conftest import send_raw


def opcode(api, name):
    return api.translate_command_name(name)


def assert_next_command_works(api):
    api.send_and_assert_command("Rce.cmdDisp.CMD_NO_OP")


def test_unknown_opcode(api):
    unknown = max(api.pipeline.dictionaries.command_id) + 0x1000
    send_raw(api, build_command(unknown, b""))
    api.assert_event("Rce.cmdDisp.InvalidCommand", [unknown], timeout=5)
    assert_next_command_works(api)


def test_short_argument_bytes(api):
    op = opcode(api, "Rce.cmdDisp.CMD_TEST_CMD_1")
    send_raw(api, build_command(op, b"\x00\x00\x00\x01"))
    api.assert_event("Rce.cmdDisp.OpCodeError", [op, "FORMAT_ERROR"], timeout=5)
    assert_next_command_works(api)


def test_long_argument_bytes(api):
    op = opcode(api, "Rce.cmdDisp.CMD_NO_OP")
    send_raw(api, build_command(op, b"\x01\x02\x03"))
    api.assert_event("Rce.cmdDisp.OpCodeError", [op, "FORMAT_ERROR"], timeout=5)
    assert_next_command_works(api)


def test_oversize_string_on_the_wire(api):
    op = opcode(api, "Rce.cmdDisp.CMD_NO_OP_STRING")
    text = b"y" * 41
    send_raw(api, build_command(op, struct.pack(">H", len(text)) + text))
    api.assert_event("Rce.cmdDisp.OpCodeError", [op, "FORMAT_ERROR"], timeout=5)
    assert_next_command_works(api)


def test_bad_enum_value_on_the_wire(api):
    op = opcode(api, "Rce.eventManager.SET_EVENT_FILTER")
    command = api.pipeline.dictionaries.command_id[op]
    # Two enum arguments; a representation value no constant has.
    sizes = [arg_type().getMaxSize() for _, _, arg_type in command.arguments]
    bad = b"\x7f" * sizes[0] + b"\x00" * sizes[1]
    send_raw(api, build_command(op, bad))
    api.assert_event("Rce.cmdDisp.OpCodeError", [op, "FORMAT_ERROR"], timeout=5)
    assert_next_command_works(api)


def test_not_a_command_packet(api):
    send_raw(api, b"\x00\x02" + b"\x00" * 8)  # a LOG descriptor on the uplink
    api.assert_event("Rce.router.PacketDropped", timeout=5)
    assert_next_command_works(api)
