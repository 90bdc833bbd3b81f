"""The HELO commands from the real GDS, against the system (RCE + HBS + serial line) paced
to the wall clock: files to the HBS and back, a flag wait released by an HBS flag and one
that times out, and the HBS power cycle."""
import random

SEND = "Rce.heloManager.HELO_SEND_FILE"
FETCH = "Rce.heloManager.HELO_FETCH_FILE"
WAIT = "Rce.heloManager.HELO_WAIT_FLAG"
CYCLE = "Rce.heloManager.HELO_POWER_CYCLE"


def test_file_to_the_hbs_and_back(api, gds, tmp_path):
    data = random.Random(8).randbytes(40_000)        # 4 s each way at 10 KB/s
    source = tmp_path / "helo.bin"
    source.write_bytes(data)
    assert api.uplink_file_and_await_completion(str(source), "/images/helo.bin", timeout=120)
    api.send_and_assert_command(SEND, ["images/helo.bin", "/in/helo.bin"], timeout=60)
    api.assert_event("Hbs.fileReceiver.FileComplete", timeout=5)
    event = api.assert_event("Rce.heloManager.SendComplete", timeout=5)
    assert "40000 bytes" in event.get_display_text()
    assert (gds.storage / "Hbs" / "in" / "helo.bin").read_bytes() == data
    api.send_and_assert_command(FETCH, ["in/helo.bin", "/back/helo.bin"], timeout=60)
    api.assert_event("Rce.heloManager.FetchComplete", timeout=5)
    assert (gds.storage / "Rce" / "back" / "helo.bin").read_bytes() == data


def test_refused_send_names_the_reason(api):
    api.send_command(SEND, ["no/such.bin", "/in/x.bin"])
    event = api.assert_event("Rce.heloManager.CommandRefused", timeout=10)
    assert "No such file or directory" in event.get_display_text()
    op = api.translate_command_name(SEND)
    api.assert_event("Rce.cmdDisp.OpCodeError", [op, "EXECUTION_ERROR"], timeout=5)


def test_wait_flag_released_by_an_hbs_flag(api):
    api.send_and_assert_command("Hbs.eventFlags.FLAG_CLEAR", ["gds_flag"], timeout=10)
    api.send_command(WAIT, ["gds_flag", 60])
    api.assert_event("Rce.heloManager.FlagWaitStarted", ["gds_flag", 60], timeout=10)
    api.send_and_assert_command("Hbs.eventFlags.FLAG_SET", ["gds_flag"], timeout=10)
    api.assert_event("Rce.heloManager.FlagReleased", timeout=10)
    op = api.translate_command_name(WAIT)
    api.assert_event("Rce.cmdDisp.OpCodeCompleted", [op], timeout=5)


def test_wait_flag_times_out(api):
    api.send_command(WAIT, ["never_set", 2])
    api.assert_event("Rce.heloManager.FlagWaitTimeout", ["never_set", 2], timeout=10)
    op = api.translate_command_name(WAIT)
    api.assert_event("Rce.cmdDisp.OpCodeError", [op, "EXECUTION_ERROR"], timeout=5)


def test_power_cycle_of_the_hbs(api):
    # The HBS boots in 30 s (settings.ini [link] hbs_boot_s), in wall time here.
    api.send_and_assert_command(CYCLE, timeout=90)
    api.assert_event("Rce.heloManager.HbsBack", timeout=5)
    api.send_and_assert_command("Hbs.cmdDisp.CMD_NO_OP", timeout=10)
