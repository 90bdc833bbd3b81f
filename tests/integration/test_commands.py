"""Commands, events and bad input through the real GDS."""
import pytest


def test_no_op(api):
    api.send_and_assert_command("Rce.cmdDisp.CMD_NO_OP")
    api.assert_event("Rce.cmdDisp.NoOpReceived", timeout=5)


def test_command_with_several_argument_types(api):
    api.send_and_assert_command("Rce.cmdDisp.CMD_TEST_CMD_1", [-123, 2.5, 250])
    event = api.assert_event("Rce.cmdDisp.TestCmd1Args", timeout=5)
    assert event.get_display_text() == "TEST_CMD_1 args: I32: -123, F32: 2.500000, U8: 250"


def test_string_argument_and_formatted_text(api):
    api.send_and_assert_command("Rce.cmdDisp.CMD_NO_OP_STRING", ["over the link"])
    event = api.assert_event("Rce.cmdDisp.NoOpStringReceived", timeout=5)
    assert event.get_display_text() == "Received a NO-OP string=over the link"


def test_out_of_range_argument_is_refused_by_the_gds(api):
    with pytest.raises(Exception):
        api.send_command("Rce.cmdDisp.CMD_TEST_CMD_1", [1, 1.0, 256])
    api.send_and_assert_command("Rce.cmdDisp.CMD_NO_OP")


def test_oversize_string_is_refused_by_the_gds(api):
    with pytest.raises(Exception):
        api.send_command("Rce.cmdDisp.CMD_NO_OP_STRING", ["x" * 41])
    api.send_and_assert_command("Rce.cmdDisp.CMD_NO_OP")
