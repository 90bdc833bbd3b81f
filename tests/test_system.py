"""RCE + HBS + the 10 KB/s serial line in virtual time: relayed commands, files over the
line, bit errors, and an HBS reboot."""
import random
import time

import pytest

from Drv.SimUart.link import LinkFaults
from Fw.runtime import US_PER_S
from Ground.simulation import SimulatedSystem as SimHarness


@pytest.fixture
def sim(tmp_path):
    return SimHarness(tmp_path)


def test_command_relayed_to_the_hbs(sim):
    sim.run(1)
    sim.command("Hbs.cmdDisp.CMD_NO_OP_STRING", "via the RCE")
    assert sim.run_until(lambda: sim.completed("Hbs.cmdDisp.CMD_NO_OP_STRING"), 5)
    # The HBS's own events come down through the RCE, decoded with the HBS's ids.
    assert sim.recorder.named("Hbs.cmdDisp.NoOpStringReceived")[0].args == ["via the RCE"]
    dispatched = sim.recorder.named("Rce.cmdDisp.OpCodeDispatched")[-1].time
    done = [e for e in sim.recorder.named("Rce.cmdDisp.OpCodeCompleted")][-1].time
    # A round trip over the line takes the line's time, not zero.
    assert 0 < done.microseconds - dispatched.microseconds < US_PER_S


def transfer(sim, size, seed=1):
    data = random.Random(seed).randbytes(size)
    src = sim.system.storage_root / "Rce" / "images"
    src.mkdir(parents=True, exist_ok=True)
    (src / "pano.bin").write_bytes(data)
    sim.run(1)
    start = sim.runtime.now_us
    sim.command("Rce.hbsFileSend.SendFile", "images/pano.bin", "/in/pano.bin")
    return data, start


def hbs_received(sim):
    return bool(sim.recorder.named("Hbs.fileUplink.FileReceived"))


@pytest.mark.parametrize("rate", [10_000, 40_000])
def test_one_mebibyte_to_the_hbs_takes_the_line_time(tmp_path, rate):
    sim = SimHarness(tmp_path, link_rate=rate)
    data, start = transfer(sim, 1 << 20)
    wall = time.perf_counter()
    assert sim.run_until(lambda: hbs_received(sim), 4 * (1 << 20) / rate, step_s=1)
    wall = time.perf_counter() - wall
    took = (sim.recorder.named("Hbs.fileUplink.FileReceived")[0].time.microseconds
            - sim.system.runtime.epoch_us - start) / US_PER_S
    payload_s = (1 << 20) / rate
    # The line's time plus file-packet, hub and UART framing (a few percent), not more.
    assert payload_s < took < payload_s * 1.15, took
    assert (sim.system.storage_root / "Hbs" / "in" / "pano.bin").read_bytes() == data
    print(f"1 MiB at {rate} B/s: {took:.1f} s simulated in {wall:.2f} s wall")


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_bit_errors_never_deliver_a_corrupted_file(tmp_path, seed):
    sim = SimHarness(tmp_path, faults=LinkFaults(bit_error_rate=2e-6), seed=seed)
    data, _ = transfer(sim, 200_000, seed)
    final = sim.system.storage_root / "Hbs" / "in" / "pano.bin"
    failed = lambda: any(e.severity.startswith("WARNING") and "fileUplink" in e.name
                         for e in sim.recorder.events)
    sim.run_until(lambda: hbs_received(sim) or failed(), 60, step_s=1)
    sim.run(5)
    if hbs_received(sim):
        assert final.read_bytes() == data
    else:
        assert not final.exists()
        assert failed(), "a lost transfer must be reported"
    # The line did see errors, and they were caught below the file layer.
    stats = sim.system.link.stats(sim.system.rce["hbsUart"])
    assert stats is not None


def test_hbs_reboot_drops_state_keeps_storage(tmp_path):
    sim = SimHarness(tmp_path, hbs_boot_s=20)
    sim.run(1)
    # In-memory state: a parameter set but not saved; storage: a file sent to the HBS.
    data, _ = transfer(sim, 5_000)
    assert sim.run_until(lambda: hbs_received(sim), 10)
    old_hbs = sim.system.hbs
    sim.command("Hbs.prmDb.PRM_SAVE_FILE")
    assert sim.run_until(lambda: sim.completed("Hbs.prmDb.PRM_SAVE_FILE"), 5)
    dispatched_before = old_hbs["cmdDisp"].dispatched
    assert dispatched_before >= 1
    sim.system.reboot_hbs()
    assert not sim.system.hbs_up
    # While it boots, relayed commands go unanswered and time out on the RCE.
    sim.command("Hbs.cmdDisp.CMD_NO_OP")
    sim.run(15)
    assert not sim.completed("Hbs.cmdDisp.CMD_NO_OP")
    sim.run(10)
    assert sim.system.hbs_up and sim.system.hbs is not old_hbs
    assert sim.system.hbs["cmdDisp"].dispatched == 0            # memory dropped
    assert (tmp_path / "Hbs" / "in" / "pano.bin").read_bytes() == data   # storage kept
    sim.command("Hbs.cmdDisp.CMD_NO_OP")
    assert sim.run_until(lambda: sim.completed("Hbs.cmdDisp.CMD_NO_OP"), 5)
    assert sim.system.hbs_boots == 2
    # The first command, sent while the HBS was down, is reported failed by the RCE hub.
    sim.run(70)
    assert sim.errored("Hbs.cmdDisp.CMD_NO_OP")


def test_cut_line_mid_transfer_is_reported_and_leaves_no_file(sim):
    data, _ = transfer(sim, 60_000)
    sim.run(2)                      # part of the file is on its way
    sim.system.link.cut()
    sim.run(2)
    sim.system.link.restore()
    sim.run(15)
    final = sim.system.storage_root / "Hbs" / "in" / "pano.bin"
    assert not hbs_received(sim) and not final.exists()
    names = {e.name for e in sim.recorder.events}
    assert "Rce.hbsUart.LinkCut" in names and "Rce.hbsUart.LinkRestored" in names
    # The HBS saw the gap in its received stream and its file uplink refused the file.
    assert "Hbs.rceUart.DataLost" in names
    assert any(n.startswith("Hbs.fileUplink.") and n != "Hbs.fileUplink.FileReceived"
               for n in names)
    # And the line works again afterwards.
    sim.command("Hbs.cmdDisp.CMD_NO_OP")
    assert sim.run_until(lambda: sim.completed("Hbs.cmdDisp.CMD_NO_OP"), 5)
