"""Telemetry, parameters across a restart, and files up and down, through the real GDS."""
import random
import time

from fprime_gds.common.testing_fw import predicates

from tests.integration.conftest import wait_connected


def test_telemetry_counts_commands(api):
    for _ in range(3):
        api.send_and_assert_command("Rce.cmdDisp.CMD_NO_OP")
    update = api.await_telemetry("Rce.cmdDisp.CommandsDispatched",
                                 predicates.greater_than_or_equal_to(3), start=0, timeout=5)
    assert update is not None
    assert update.get_val() >= 3
    # Time tags come from the scheduler's clock in the dictionary's workstation time base.
    assert update.get_time().seconds > 1_700_000_000


def test_event_time_tags_advance(api):
    first = api.send_and_assert_command("Rce.cmdDisp.CMD_NO_OP")[0].get_time()
    time.sleep(0.3)
    second = api.send_and_assert_command("Rce.cmdDisp.CMD_NO_OP")[0].get_time()
    assert second > first


def test_parameter_set_save_restart_restore(api, gds):
    api.send_and_assert_command("Rce.comDriver.RECONNECT_INTERVAL_MS_PRM_SET", [350])
    api.send_and_assert_command("Rce.comDriver.RECONNECT_INTERVAL_MS_PRM_SAVE")
    api.send_and_assert_command("Rce.prmDb.PRM_SAVE_FILE")
    api.assert_event("Rce.prmDb.PrmFileSaveComplete", timeout=5)
    gds.stop_deployment()
    api.clear_histories()
    gds.start_deployment()
    wait_connected(api)
    # The restarted deployment read its parameter file and loaded the saved value.
    api.assert_event("Rce.prmDb.PrmFileLoadComplete", timeout=10)
    api.assert_event("Rce.comDriver.ReconnectIntervalSet", [350], timeout=10)


def test_file_uplink_is_byte_identical(api, gds, tmp_path):
    data = random.Random(7).randbytes(20_000)
    source = tmp_path / "uplink.bin"
    source.write_bytes(data)
    assert api.uplink_file_and_await_completion(str(source), "/up/uplink.bin", timeout=120)
    stored = gds.storage / "Rce" / "up" / "uplink.bin"
    assert stored.read_bytes() == data


def test_file_downlink_is_byte_identical(api, gds):
    data = random.Random(8).randbytes(15_000)
    (gds.storage / "Rce" / "down").mkdir(parents=True, exist_ok=True)
    (gds.storage / "Rce" / "down" / "science.bin").write_bytes(data)
    api.send_and_assert_command("Rce.fileDownlink.SendFile", ["down/science.bin", "science.bin"])
    api.assert_event("Rce.fileDownlink.FileSent", timeout=30)
    arrived = gds.files / "fprime-downlink" / "science.bin"
    deadline = time.monotonic() + 10
    while not (arrived.exists() and arrived.read_bytes() == data) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert arrived.read_bytes() == data
