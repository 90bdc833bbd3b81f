"""The sandbox itself (Components/LocalizerLauncher/sandbox.py and jail.py): what a program in it
sees and what confines it, how a run's end is classified, and what an unprivileged HBS lacks."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from Components.LocalizerLauncher import sandbox
from Components.LocalizerLauncher.test.rig import Rig, payload_package, still_running

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def introspection(tmp_path_factory):
    """What the introspect payload saw from inside a full sandbox with the default limits."""
    folder = tmp_path_factory.mktemp("introspect")
    rig = Rig(folder, "introspect")
    (folder / "host-secret.txt").write_text("not for the sandbox")
    rig.put_input({"prior": [0, 0]}, files={"pano/left.png": b"\x89PNG" + bytes(100)})
    # A root-only input (as atomic writes leave them): the program reads its copy all the same.
    os.chmod(rig.storage / "loc/in/pano/left.png", 0o600)
    assert rig.run(timeout_s=120) == "OK", rig.events("RunFailed")
    return rig, json.loads((rig.storage / "loc/out/result.json").read_text())


def test_the_program_runs_unprivileged_as_pid_2_of_its_own_namespace(introspection):
    _, seen = introspection
    assert (seen["uid"], seen["euid"], seen["gid"], seen["groups"]) == (65534, 65534, 65534, [])
    assert seen["pid"] == 2                          # the jail's init is PID 1
    assert seen["hostname"] == "hbs-sandbox"
    assert seen["interfaces"] == ["lo"]              # a network namespace of its own
    assert seen["cwd"] == "/program"
    assert seen["argv"][1:] == ["localize", "/input/input.json", "--output", "/output/result.json"]


def test_the_program_sees_only_its_input_output_program_and_the_interpreter(introspection):
    rig, seen = introspection
    view = sandbox.interpreter_view()
    # Mounted into the jail: the interpreter's view (read-only binds), the program, the input
    # copy, the output folder, three devices; nothing else.
    expected = set(view.binds) | {"/program", "/output", "/dev/null", "/dev/zero", "/dev/urandom"}
    assert set(seen["mounts"]) == expected
    # The base interpreter's own site-packages are hidden: the venv's are its libraries.
    assert view.hide and seen["base_site_packages"] == []
    assert sorted(seen["input"]) == ["input.json", "pano"]
    assert "/input/pano/left.png" in seen["seen"]
    # The rest of the jail is its skeleton: the folders leading to those mounts and the links.
    for path in seen["seen"]:
        assert path.startswith("/input") or path in view.links or \
            any(m.startswith(path + "/") for m in expected), path
    # Nothing of the host beyond that: not the storage, not the test's files, no /proc, /etc, /tmp
    # (but for the interpreter's own view, wherever the clone and its venv are: /tmp/clone/.venv).
    everything = seen["seen"] + seen["mounts"]

    def under(path: str, root: str) -> bool:
        return path == root or path.startswith(root + "/")

    def of_the_view(path: str) -> bool:
        return any(under(path, m) or m.startswith(path + "/") for m in view.binds)

    for absent in (str(rig.storage), str(rig.folder / "host-secret.txt")):
        assert not any(under(p, absent) for p in everything), absent
    for absent in ("/proc", "/etc/passwd", "/tmp", "/sys", "/home", "/usr/bin", "/bin/sh"):
        assert not any(under(p, absent) and not of_the_view(p) for p in everything), absent


def test_the_limits_affinity_and_scheduling_class_apply(introspection):
    _, seen = introspection
    limits = seen["limits"]
    assert limits["AS"] == [1 << 30, 1 << 30]
    assert limits["NPROC"] == [64, 64]
    assert limits["FSIZE"] == [64 << 20, 64 << 20]
    assert limits["CPU"] == [600, 600 + 5]
    assert limits["CORE"] == [0, 0]
    assert seen["cpus"] == [0]
    assert seen["policy"] == os.SCHED_BATCH


def test_idle_class_and_another_cpu_and_limits_from_parameters(tmp_path):
    rig = Rig(tmp_path, "introspect")
    rig.put_input()
    cpus = sorted(os.sched_getaffinity(0))
    rig.t.paramSet_SCHED_CLASS("IDLE")
    rig.t.paramSet_CPU_MASK(1 << cpus[-1])
    rig.t.paramSet_ADDRESS_SPACE_MIB(512)
    rig.t.paramSet_SANDBOX_UID(65533)
    rig.t.paramSet_SANDBOX_GID(65532)
    rig.launcher.loadParameters()
    assert rig.run() == "OK"
    seen = json.loads((rig.storage / "loc/out/result.json").read_text())
    assert seen["policy"] == os.SCHED_IDLE and seen["cpus"] == [cpus[-1]]
    assert seen["limits"]["AS"] == [512 << 20, 512 << 20]
    assert (seen["uid"], seen["gid"]) == (65533, 65532)


def test_the_program_gets_a_readonly_copy_of_its_input_and_the_storage_is_untouched(tmp_path):
    rig = Rig(tmp_path, "write_outside")
    rig.put_input({"outside": [str(tmp_path / "storage" / "loc" / "in" / "input.json"),
                               str(tmp_path / "escaped.txt")]})
    before = {p: p.read_bytes() for p in rig.storage.rglob("*") if p.is_file()}
    assert rig.run() == "EXECUTION_ERROR"
    assert "refused 9 of 9 writes outside /output" in rig.events("RunFailed")[0].args[6]
    after = {p: p.read_bytes() for p in rig.storage.rglob("*") if p.is_file() and ".integrity" not in p.parts}
    assert {p: d for p, d in before.items() if ".integrity" not in p.parts} == after
    assert not (tmp_path / "escaped.txt").exists()


# ----------------------------------------------------------------------------- classify
LIMITS = sandbox.Limits(address_space=1 << 30, processes=64, file_size=1 << 26, cpu_s=10,
                        cpus=(0,), sched="batch", uid=65534, gid=65534)


@pytest.mark.parametrize("report,outcome,detail", [
    (sandbox.Report("", exit_status=0, result=Path("r")), "OK", "exit status 0"),
    (sandbox.Report("", exit_status=0), "NO_RESULT", "no result"),
    (sandbox.Report("", exit_status=2, stderr_tail="error: map package not found\n"), "EXIT_STATUS",
     "exit status 2: error: map package not found"),
    (sandbox.Report("", exit_status=3, stderr_tail="error: out of memory\n"), "MEMORY_LIMIT", "1024 MiB"),
    (sandbox.Report("", exit_status=1, stderr_tail="RuntimeError: can't start new thread\n"),
     "PROCESS_LIMIT", "limit 64"),
    (sandbox.Report("", exit_status=1, stderr_tail="OSError: [Errno 27] File too large\n"),
     "FILE_SIZE_LIMIT", "67108864 bytes"),
    (sandbox.Report("", signal=signal.SIGSEGV), "SIGNAL", "SIGSEGV"),
    (sandbox.Report("", signal=signal.SIGXCPU), "CPU_LIMIT", "10 s"),
    (sandbox.Report("", signal=signal.SIGKILL, cpu_s=15.0), "CPU_LIMIT", "SIGKILL"),
    (sandbox.Report("", signal=signal.SIGKILL, cpu_s=1.0), "SIGNAL", "SIGKILL"),
    (sandbox.Report("", signal=signal.SIGXFSZ), "FILE_SIZE_LIMIT", "SIGXFSZ"),
    (sandbox.Report("", signal=signal.SIGKILL, timed_out=True), "TIMEOUT", "timeout"),
])
def test_how_a_run_ended_is_classified(report, outcome, detail):
    got, text = sandbox.classify(report, LIMITS)
    assert got == outcome and detail in text


def test_cpu_time_limit_kills_an_endless_loop(tmp_path):
    rig = Rig(tmp_path, "endless_loop")
    rig.put_input()
    rig.t.paramSet_CPU_TIME_S(1)
    rig.launcher.loadParameters()
    assert rig.run(timeout_s=120) == "EXECUTION_ERROR"
    failed = rig.events("RunFailed")[0].args
    assert failed[1] == "CPU_LIMIT" and failed[3] == "SIGXCPU"
    assert still_running(rig.launcher.last_report) == []


def test_the_program_tree_dies_with_the_jail_even_if_it_leaves_its_process_group(tmp_path):
    source = payload_package(tmp_path, "tiny_localizer")
    # A program that starts a detached grandchild in a session of its own, then succeeds.
    (source / "__main__.py").write_text(
        "import os, runpy, time\n"
        "if os.fork() == 0:\n"
        "    os.setsid()\n"
        "    if os.fork() == 0:\n"
        "        time.sleep(3600)\n"
        "    os._exit(0)\n"
        "runpy.run_path(os.path.join(os.path.dirname(__file__), 'main.py'), run_name='__main__')\n")
    (source / "main.py").write_text((Path(__file__).parent / "payloads/tiny_localizer.py").read_text())
    rig = Rig(tmp_path, source)
    rig.put_input()
    assert rig.run() == "OK"
    assert still_running(rig.launcher.last_report) == []


# --------------------------------------------------------------------------- privileges
def without_capabilities(code: str) -> subprocess.CompletedProcess:
    """Runs Python code as this root user but with every capability dropped (setpriv)."""
    return subprocess.run(["setpriv", "--bounding-set", "-all", "--inh-caps", "-all", "--",
                           sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True,
                          timeout=300, env=dict(os.environ, PYTHONPATH=str(REPO)))


def test_without_privileges_every_part_of_the_sandbox_is_missing():
    p = without_capabilities("from Components.LocalizerLauncher import sandbox\n"
                             "print(sandbox.missing_features())")
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == str(list(sandbox.FEATURES))


def test_an_unprivileged_launcher_refuses_then_runs_degraded_when_allowed(tmp_path):
    code = f"""
import json
from pathlib import Path
from Components.LocalizerLauncher.test.rig import Rig
out = {{}}
for allowed in (False, True):
    rig = Rig(Path({str(tmp_path)!r}) / str(allowed), "introspect", allow_degraded=allowed)
    rig.put_input()
    out[str(allowed)] = {{"response": rig.run(), "events": [[e.name, e.severity, e.args] for e in rig.t.events]}}
    if allowed:
        out["seen"] = json.loads((rig.storage / "loc/out/result.json").read_text())
print(json.dumps(out))
"""
    p = without_capabilities(code)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout.strip().splitlines()[-1])
    strict, lenient, seen = out["False"], out["True"], out["seen"]
    assert strict["response"] == "EXECUTION_ERROR"
    refused = [e for e in strict["events"] if e[0] == "LaunchRefused"][0]
    assert "sandbox incomplete, missing mount namespace and chroot jail" in refused[2][1]
    assert lenient["response"] == "OK"
    degraded = [e for e in lenient["events"] if e[0] == "SandboxDegraded"][0]
    assert degraded[1] == "WARNING_HI" and "unprivileged uid/gid" in degraded[2][0]
    # What a degraded sandbox still enforces: the limits, the affinity, the scheduling class.
    assert seen["limits"]["AS"] == [1 << 30, 1 << 30] and seen["cpus"] == [0]
    assert seen["policy"] == os.SCHED_BATCH
    assert seen["uid"] == 0 and seen["input"] is None      # no jail, no uid change
