"""The ground commands the HBS through the RCE (hub pattern) with one merged dictionary."""


def test_hbs_command_relayed_and_completed(api):
    api.send_and_assert_command("Hbs.cmdDisp.CMD_NO_OP_STRING", ["hello HBS"], timeout=10)
    # The HBS's own event, relayed down through the RCE and decoded with the HBS's ids.
    event = api.assert_event("Hbs.cmdDisp.NoOpStringReceived", ["hello HBS"], timeout=5)
    assert event.get_display_text() == "Received a NO-OP string=hello HBS"
    # Both dispatchers saw it: the RCE's sent it to its hub, the HBS's ran it.
    op = api.translate_command_name("Hbs.cmdDisp.CMD_NO_OP_STRING")
    api.assert_event("Rce.cmdDisp.OpCodeCompleted", [op], timeout=5)
    api.assert_event("Hbs.cmdDisp.OpCodeCompleted", [op], timeout=5)


def test_hbs_telemetry_comes_down(api):
    from fprime_gds.common.testing_fw import predicates
    api.send_and_assert_command("Hbs.cmdDisp.CMD_NO_OP", timeout=10)
    update = api.await_telemetry("Hbs.cmdDisp.CommandsDispatched",
                                 predicates.greater_than_or_equal_to(1), start=0, timeout=10)
    assert update is not None


def test_file_to_the_hbs_through_the_rce(api, gds, tmp_path):
    import random
    data = random.Random(3).randbytes(30_000)
    source = tmp_path / "pano.bin"
    source.write_bytes(data)
    assert api.uplink_file_and_await_completion(str(source), "/images/pano.bin", timeout=120)
    api.send_and_assert_command("Rce.hbsFileSend.SendFile", ["images/pano.bin", "/in/pano.bin"],
                                timeout=10)
    api.assert_event("Hbs.fileUplink.FileReceived", timeout=30)
    assert (gds.storage / "Hbs" / "in" / "pano.bin").read_bytes() == data
