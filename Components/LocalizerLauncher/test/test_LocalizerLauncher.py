"""Tester-based tests of Components.LocalizerLauncher: runs in the real sandbox (this machine and
CI run as root), refusals, the modelled duration, cancel, power-off, run comparison."""
from __future__ import annotations

import json
import threading

import pytest

from Components.Integrity.checksums import md5_file
from Components.LocalizerLauncher import compare, program, sandbox
from Components.LocalizerLauncher.test.rig import Rig, payload_package, still_running
from Fw.runtime import Runtime, US_PER_S, seconds


@pytest.fixture
def rig(tmp_path):
    return Rig(tmp_path)


def test_full_sandbox_is_available_on_this_machine():
    # The project's machines run as root: the full sandbox is what every other test runs in.
    assert sandbox.missing_features() == [], "run the tests as root: the sandbox needs its privileges"


# ------------------------------------------------------------------------------------ runs
def test_run_writes_the_result_and_its_md5_and_protects_both(rig):
    rig.put_input({"prior": [4354012.25, 1093020.5]})
    assert rig.run() == "OK"
    result = rig.storage / "loc/out/result.json"
    doc = json.loads(result.read_text())
    assert doc["position"] == [4354012.25, 1093020.5]
    md5 = md5_file(result)
    assert (rig.storage / "loc/out/result.json.md5").read_text() == f"{md5}  result.json\n"
    done = rig.events("RunCompleted")[0].args
    assert done[0] == "loc/out/result.json" and done[1] == md5
    assert done[2] > 0 and done[5] == pytest.approx(32.0)       # peak memory, modelled seconds
    protected = [e.args[0] for e in rig.events("FileProtected")]
    assert "loc/out/result.json" in protected and "loc/out/result.json.md5" in protected
    assert rig.integrity.verify("loc/out", "POST_RUN") == "VERIFIED"
    rig.t.assert_tlm_RunsCompleted(0, 1)
    assert rig.t.tlm_named("LastOutcome")[-1].value == "OK"
    # Nothing is left of the run: no process, no scratch folder.
    assert still_running(rig.launcher.last_report) == []
    assert list((rig.storage / ".sandbox").iterdir()) == []


def test_inputs_and_program_are_verified_before_launch_and_the_result_after(rig):
    rig.put_input()
    assert rig.run() == "OK"
    verified = [(e.args[0], e.args[1]) for e in rig.events("Verified")]
    assert verified == [("loc/in", "PRE_LAUNCH"), (program.MANIFEST, "PRE_LAUNCH"),
                        ("loc/out/result.json", "POST_RUN"), ("loc/in", "POST_RUN")]


def test_the_run_takes_the_modelled_time_in_virtual_time(rig):
    rig.put_input()
    rig.t.paramSet_RUN_MODEL_S(5.0)
    rig.launcher.loadParameters()
    start = rig.runtime.now_us
    seq = rig.command("LOC_RUN", "loc/in/input.json", "loc/out/r.json", 60)
    rig.runtime.run_until(start + seconds(5) - 1)
    assert rig.response(seq) is None                      # still running at 4.999999 s
    rig.runtime.run_for(2)
    assert rig.response(seq) == "OK"                      # done at 5 s exactly
    # The timeout wins over a longer model.
    rig.t.paramSet_RUN_MODEL_S(500.0)
    rig.launcher.loadParameters()
    start = rig.runtime.now_us
    seq = rig.command("LOC_RUN", "loc/in/input.json", "loc/out/r2.json", 20)
    rig.runtime.run_until(start + seconds(20) - 1)
    assert rig.response(seq) is None
    rig.runtime.run_for(2)
    assert rig.response(seq) == "OK"


def test_a_timed_out_run_ends_at_its_timeout(tmp_path):
    rig = Rig(tmp_path, "endless_loop")
    rig.put_input()
    start = rig.runtime.now_us
    seq = rig.command("LOC_RUN", "loc/in/input.json", "loc/out/r.json", 1)  # the loop burns CPU until then
    rig.runtime.run_until(start + seconds(1) - 1)
    assert rig.response(seq) is None
    rig.runtime.run_for(2)
    assert rig.response(seq) == "EXECUTION_ERROR"
    failed = rig.events("RunFailed")[0].args
    assert failed[1] == "TIMEOUT" and failed[3] == "SIGKILL"
    assert still_running(rig.launcher.last_report) == []


def test_a_paced_runtime_keeps_running_while_the_program_runs(tmp_path):
    runtime = Runtime(paced=True, acceleration=1.0)
    rig = Rig(tmp_path, runtime=runtime)
    rig.put_input({"prior": [0, 0], "sleep_s": 1.5})
    rig.t.paramSet_RUN_MODEL_S(0.0)
    rig.launcher.loadParameters()
    ticks = []
    runtime.every(seconds(0.1), lambda: ticks.append(rig.response(1)))
    seq = rig.command("LOC_RUN", "loc/in/input.json", "loc/out/r.json", 30)
    deadline = runtime.now_us + seconds(30)
    while rig.response(seq) is None and runtime.now_us < deadline:
        runtime.run_for(seconds(0.1))
    assert rig.response(seq) == "OK"
    # The scheduler ticked on while the program slept: the run was not on its thread.
    assert ticks.count(None) >= 5


def test_cancel_kills_the_run(tmp_path):
    rig = Rig(tmp_path, "endless_loop")
    rig.put_input()
    seq = rig.command("LOC_RUN", "loc/in/input.json", "loc/out/r.json", 60)
    rig.runtime.run_for(seconds(1))
    cancel = rig.command("LOC_CANCEL")
    assert rig.response(cancel) == "OK" and rig.response(seq) == "EXECUTION_ERROR"
    assert rig.events("RunFailed")[0].args[1] == "CANCELED"
    assert still_running(rig.launcher.last_report) == []
    again = rig.command("LOC_CANCEL")
    assert rig.response(again) == "EXECUTION_ERROR" and rig.events("NothingToCancel")


def test_power_off_kills_the_run_and_the_next_boot_cleans_up(tmp_path):
    rig = Rig(tmp_path, "endless_loop")
    rig.put_input()
    rig.command("LOC_RUN", "loc/in/input.json", "loc/out/r.json", 60)
    rig.runtime.run_for(seconds(1))
    handle = rig.launcher.run.handle
    rig.launcher.shutdown()
    rig.launcher.halt()
    assert handle.canceled and not rig.launcher.run.thread.is_alive()
    rig.runtime.run_for(seconds(70))                  # its timers fire on a halted component
    assert rig.t.cmd_responses == [] and not rig.events("RunCompleted")
    assert any((rig.storage / ".sandbox").iterdir())
    reborn = Rig(tmp_path, "endless_loop")            # the next boot, same storage
    assert not (reborn.storage / ".sandbox").exists()
    assert not reborn.events("ProgramInstalled")      # the installed program is kept


def test_result_seu_injection_changes_one_byte_before_the_md5(rig):
    rig.put_input()
    assert rig.run(output="loc/a/result.json") == "OK"
    rig.launcher.inject_result_seu(10, 0x01)
    assert rig.run(output="loc/b/result.json") == "OK"
    a = (rig.storage / "loc/a/result.json").read_bytes()
    b = (rig.storage / "loc/b/result.json").read_bytes()
    assert a[10] ^ b[10] == 0x01
    assert (rig.storage / "loc/b/result.json.md5").read_text().split()[0] == md5_file(rig.storage / "loc/b/result.json")
    with pytest.raises(ValueError):
        rig.launcher.inject_result_seu(0, 0)


# ------------------------------------------------------------------------------- refusals
@pytest.mark.parametrize("input,output,timeout,reason", [
    ("../escape.json", "loc/out/r.json", 10, "escapes the storage root"),
    ("loc/in/input.json", "/../../etc/r.json", 10, "escapes the storage root"),
    ("loc/in/missing.json", "loc/out/r.json", 10, "does not exist"),
    ("loc/in/input.json", "loc/out/r.json", 0, "timeout_s must be positive"),
    ("loc/in/input.json", "loc/in/r.json", 10, "inside the input folder"),
    ("loc/in/input.json", "loc", 10, "names a folder"),
    ("loc/in/input.json", ".integrity/x.json", 10, "reserved folder"),
    ("loc/in/input.json", "program/x.json", 10, "reserved folder"),
    ("top.json", "loc/out/r.json", 10, "its own folder"),
])
def test_bad_arguments_are_refused(rig, input, output, timeout, reason):
    rig.put_input()
    (rig.storage / "top.json").write_text("{}")
    seq = rig.command("LOC_RUN", input, output, timeout)
    assert rig.response(seq) == "VALIDATION_ERROR"
    refused = rig.events("LaunchRefused")
    assert refused and reason in refused[0].args[1], refused[0].args
    assert not rig.events("RunStarted")


def test_a_second_run_while_one_runs_is_busy(tmp_path):
    rig = Rig(tmp_path, "endless_loop")
    rig.put_input()
    first = rig.command("LOC_RUN", "loc/in/input.json", "loc/out/r.json", 1)  # the loop burns CPU until then
    second = rig.command("LOC_RUN", "loc/in/input.json", "loc/out/r2.json", 1)
    assert rig.response(second) == "BUSY" and "in progress" in rig.events("LaunchRefused")[0].args[1]
    install = rig.command("LOC_INSTALL_PROGRAM")
    assert rig.response(install) == "BUSY"
    rig.runtime.run_for(seconds(5))
    assert rig.response(first) == "EXECUTION_ERROR"


def test_unprotected_input_is_refused(rig):
    rig.put_input(protect=False)
    assert rig.run() == "EXECUTION_ERROR"
    assert "UNPROTECTED" in rig.events("LaunchRefused")[0].args[1]
    assert rig.events("FileUnprotected")


def test_unrepairable_input_is_refused_and_left_as_it_was(rig):
    rig.put_input(files={"map.bin": bytes(range(256)) * 40})
    path = rig.storage / "loc/in/map.bin"
    damaged = bytes(b ^ 0xFF for b in path.read_bytes())
    path.write_bytes(damaged)
    assert rig.run() == "EXECUTION_ERROR"
    assert "UNREPAIRABLE" in rig.events("LaunchRefused")[0].args[1]
    assert rig.events("FileUnrepairable")[0].args[:2] == ["loc/in/map.bin", "PRE_LAUNCH"]
    assert path.read_bytes() == damaged and not rig.events("RunStarted")


def test_a_flipped_bit_in_the_program_is_repaired_before_launch(rig):
    rig.put_input()
    main = rig.storage / "program/payload/__main__.py"
    data = bytearray(main.read_bytes())
    data[20] ^= 0x04
    main.write_bytes(bytes(data))
    assert rig.run() == "OK"
    repaired = rig.events("FileRepaired")[0].args
    assert repaired[:3] == ["program/payload/__main__.py", "PRE_LAUNCH", 1]


def test_a_program_changed_beyond_repair_or_added_to_is_refused(rig):
    rig.put_input()
    stray = rig.storage / "program/payload/stray.py"
    stray.write_text("import os\n")
    assert rig.run() == "EXECUTION_ERROR"
    assert f"program {program.MANIFEST}: UNREPAIRABLE" in rig.events("LaunchRefused")[0].args[1]
    assert "not listed in the manifest" in rig.events("FileUnrepairable")[0].args[2]
    stray.unlink()
    rig.t.clearHistory()
    rig.ti.clearHistory()
    # Reinstalling from the deployment's image restores it.
    (rig.storage / "program/payload/__main__.py").write_text("raise SystemExit(1)\n")
    assert rig.run() == "EXECUTION_ERROR"
    assert rig.response(rig.command("LOC_INSTALL_PROGRAM")) == "OK"
    assert rig.run(output="loc/out/again.json") == "OK"


def test_without_privileges_it_refuses_unless_degraded_is_allowed(tmp_path, monkeypatch):
    monkeypatch.setattr(sandbox, "missing_features", lambda: list(sandbox.FEATURES))
    rig = Rig(tmp_path / "strict")
    rig.put_input()
    assert rig.run() == "EXECUTION_ERROR"
    reason = rig.events("LaunchRefused")[0].args[1]
    assert "mount namespace and chroot jail" in reason and "network namespace" in reason
    rig = Rig(tmp_path / "lenient", allow_degraded=True)
    rig.put_input()
    assert rig.run() == "OK"
    warning = rig.events("SandboxDegraded")[0]
    assert warning.severity == "WARNING_HI"
    assert warning.args[0] == ("mount namespace and chroot jail, PID namespace, network namespace, "
                               "unprivileged uid/gid")
    assert rig.events("RunStarted")[0].args[3] == "degraded"


def test_bad_cpu_mask_and_zero_limits_are_refused(rig):
    rig.put_input()
    rig.t.paramSet_CPU_MASK(1 << 31)
    rig.launcher.loadParameters()
    assert rig.run() == "VALIDATION_ERROR"
    assert "CPU_MASK" in rig.events("LaunchRefused")[0].args[1]
    rig.t.paramSet_CPU_MASK(1)
    rig.t.paramSet_MAX_PROCESSES(0)
    rig.launcher.loadParameters()
    assert rig.run() == "VALIDATION_ERROR"
    assert "MAX_PROCESSES must be positive" in rig.events("LaunchRefused")[1].args[1]


def test_program_install_failure_is_reported(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    rig = Rig(tmp_path, empty)
    assert "not a Python package" in rig.events("ProgramInstallFailed")[0].args[0]
    rig.put_input()
    assert rig.run() == "EXECUTION_ERROR"
    assert "MISSING" in rig.events("LaunchRefused")[0].args[1]


# ------------------------------------------------------------------------------ compare
def two_runs(rig, seu: bool = False):
    rig.put_input({"prior": [4354012.25, 1093020.5]})
    assert rig.run(output="loc/run_a/result.json") == "OK"
    if seu:
        size = (rig.storage / "loc/run_a/result.json").stat().st_size
        rig.launcher.inject_result_seu(size // 2, 0x01)
    assert rig.run(output="loc/run_b/result.json") == "OK"


def compare_runs(rig, a="loc/run_a/result.json", b="loc/run_b/result.json", out="loc/final.json"):
    return rig.response(rig.command("LOC_COMPARE", a, b, out))


def test_agreeing_runs_give_a_final_result_with_both_md5s(rig):
    two_runs(rig)
    a, b = (json.loads((rig.storage / f"loc/run_{x}/result.json").read_text()) for x in "ab")
    assert a["timings_s"] != b["timings_s"]          # the files differ; their results do not
    assert compare_runs(rig) == "OK"
    final_path = rig.storage / "loc/final.json"
    final = json.loads(final_path.read_text())
    assert final["format"] == "localizer-result/1" and final["status"] == "ok" and final["runs_agreed"]
    assert final["run_md5s"] == [md5_file(rig.storage / f"loc/run_{x}/result.json") for x in "ab"]
    assert final["run_md5s"][0] != final["run_md5s"][1]
    assert final["compared_md5s"][0] == final["compared_md5s"][1]
    # Run A's answer, every field of it, extended by the comparison (its MD5 recomputed).
    assert {k: final[k] for k in a if k != "md5"} == {k: v for k, v in a.items() if k != "md5"}
    assert final["reason"] == ""
    assert final["md5"] == compare.canonical_md5(final)
    md5 = md5_file(final_path)
    assert (rig.storage / "loc/final.json.md5").read_text() == f"{md5}  final.json\n"
    assert rig.events("RunsAgreed")[0].args == ["loc/final.json", md5]
    assert rig.integrity.verify("loc/final.json", "ON_READ") == "VERIFIED"


def test_a_flipped_byte_in_one_run_is_an_seu_suspected(rig):
    two_runs(rig, seu=True)
    assert compare_runs(rig) == "EXECUTION_ERROR"
    final = json.loads((rig.storage / "loc/final.json").read_text())
    assert final["status"] == "seu_suspected" and final["runs_agreed"] is False
    assert "position" not in final and final["reason"]
    event = rig.events("SeuSuspected")[0]
    assert event.severity == "WARNING_HI"
    assert event.args[:2] == ["loc/run_a/result.json", "loc/run_b/result.json"]
    assert (rig.storage / "loc/final.json.md5").read_text().split()[0] == md5_file(rig.storage / "loc/final.json")


def test_a_result_differing_from_its_md5_file_is_an_seu_suspected(rig):
    two_runs(rig)
    md5_path = rig.storage / "loc/run_b/result.json.md5"
    md5_path.write_text("0" * 32 + "  result.json\n")
    rig.integrity.protect("loc/run_b/result.json.md5")
    assert compare_runs(rig) == "EXECUTION_ERROR"
    final = json.loads((rig.storage / "loc/final.json").read_text())
    assert "differs from its .md5 file" in final["reason"]


def test_storage_flips_in_a_result_are_repaired_on_read_and_the_runs_agree(rig):
    two_runs(rig)
    path = rig.storage / "loc/run_b/result.json"
    data = bytearray(path.read_bytes())
    for i in range(5, 15):
        data[i] ^= 0x20
    path.write_bytes(bytes(data))
    assert compare_runs(rig) == "OK"
    assert rig.events("FileRepaired")[0].args[:3] == ["loc/run_b/result.json", "ON_READ", 10]


@pytest.mark.parametrize("a,b,out,reason,response", [
    ("loc/run_a/result.json", "loc/nope.json", "loc/final.json", "does not exist", "EXECUTION_ERROR"),
    ("../x.json", "loc/run_b/result.json", "loc/final.json", "escapes", "VALIDATION_ERROR"),
    ("loc/run_a/result.json", "loc/run_b/result.json", "loc", "names a folder", "VALIDATION_ERROR"),
])
def test_compare_refuses_bad_arguments(rig, a, b, out, reason, response):
    two_runs(rig)
    assert compare_runs(rig, a, b, out) == response
    assert reason in rig.events("CompareFailed")[0].args[1]
    assert not (rig.storage / "loc/final.json").exists()


def test_worker_failure_is_reported_not_raised(rig, monkeypatch):
    def explode(request, handle):
        raise RuntimeError("boom")
    monkeypatch.setattr(sandbox, "run", explode)
    rig.put_input()
    assert rig.run() == "EXECUTION_ERROR"
    failed = rig.events("RunFailed")[0].args
    assert failed[1] == "SANDBOX_ERROR" and "RuntimeError: boom" in failed[6]


# --------------------------------------------------------------------- simulation hooks
def test_a_runner_put_in_place_of_the_sandbox_runs_every_launch(rig):
    calls = []

    def runner(request, handle):
        calls.append(request.input_name)
        return sandbox.run(request, handle)
    rig.launcher.runner = runner
    rig.put_input()
    assert rig.run() == "OK"
    assert calls == ["input.json"]
    assert rig.events("RunCompleted")


def test_a_comparison_seu_changes_one_value_of_the_final_result_before_its_md5(rig):
    two_runs(rig)
    rig.launcher.inject_compare_seu(0.0, 5)        # the first value in key order: "ambiguous"
    assert compare_runs(rig) == "OK"               # nothing on the HBS can see it
    final = json.loads((rig.storage / "loc/final.json").read_text())
    assert final["ambiguous"] is True and final["md5"] == compare.canonical_md5(final)
    # What both runs computed, and what the final result now holds, differ.
    content = {k: v for k, v in final.items()
               if k not in compare.VOLATILE and k not in ("runs_agreed", "run_md5s", "compared_md5s",
                                                          "compared_excludes", "runs", "reason")}
    assert compare.canonical_md5(content) != final["compared_md5s"][0] == final["compared_md5s"][1]
    # Once only: the next comparison is clean.
    assert compare_runs(rig, out="loc/final2.json") == "OK"
    assert json.loads((rig.storage / "loc/final2.json").read_text())["ambiguous"] is False
    with pytest.raises(ValueError):
        rig.launcher.inject_compare_seu(1.0, 0)
