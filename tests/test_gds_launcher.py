"""`python -m Ground.gds`: F Prime's standard mode (fprime-gds -d build-artifacts/<D> launches
the deployment itself), the fprime-cli commands it prints run exactly as printed, and it never
claims a session it does not have."""
from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from Ground import ports
from Ground.session import GdsSession, GdsStartError

ROOT = Path(__file__).resolve().parent.parent
VENV_BIN = str(Path(sys.executable).parent)


def launch(tmp_path, *args, **popen) -> tuple[subprocess.Popen, list[str]]:
    """Starts the launcher and reads its report up to "Ctrl-C to stop." (or its end)."""
    launcher = subprocess.Popen(
        [sys.executable, "-m", "Ground.gds", *args, "--logs", str(tmp_path)], cwd=ROOT,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen)
    lines = []
    while not lines or "Ctrl-C to stop." not in lines[-1]:
        line = launcher.stdout.readline()
        if not line:
            break
        lines.append(line)
    return launcher, lines


def stop(launcher: subprocess.Popen) -> None:
    if launcher.poll() is None:
        launcher.send_signal(signal.SIGINT)
        try:
            launcher.wait(30)
        except subprocess.TimeoutExpired:
            launcher.kill()
            launcher.wait()


def printed_commands(lines: list[str]) -> dict[str, str]:
    """The fprime-cli lines of the report, by the comment printed above each."""
    commands, what = {}, None
    for line in (line.strip() for line in lines):
        if line.startswith("# "):
            what = line[2:]
        elif what is not None and "fprime-cli" in line:
            commands[what] = line
            what = None
    return commands


def no_venv_env() -> dict[str, str]:
    """A shell as the README leaves it: no activated venv, the venv's bin not on PATH."""
    env = {k: v for k, v in os.environ.items() if k != "VIRTUAL_ENV"}
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                  if p and p != VENV_BIN) or "/usr/bin:/bin"
    return env


def pasted(line: str, **kw) -> subprocess.Popen:
    """Runs a printed line as a shell runs it when pasted, from another folder."""
    return subprocess.Popen(["bash", "-c", line], env=no_venv_env(), cwd="/", **kw)


def wait_for_text(path: Path, texts: list[str], timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        content = path.read_text(errors="replace") if path.exists() else ""
        if all(t in content for t in texts):
            return True
        time.sleep(0.5)
    return False


def _group_socket_inodes(pgid: int) -> set[str]:
    """The socket inodes every process of a process group holds open."""
    inodes = set()
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            if os.getpgid(int(pid)) != pgid:
                continue
            for fd in os.listdir(f"/proc/{pid}/fd"):
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
                if target.startswith("socket:["):
                    inodes.add(target[8:-1])
        except (ProcessLookupError, FileNotFoundError, PermissionError):
            continue
    return inodes


def wait_subscribed(follower: subprocess.Popen, socket_path: str, timeout: float) -> bool:
    """True once a follower started in its own session (an fprime-cli events or channels) is
    connected to the session's ZeroMQ publisher at ``socket_path``: fprime-cli registers its
    histories right after it connects, and what the GDS publishes before that, it never sees.
    Waiting for the connection (seen by ``ss``: the publisher's accepted socket, its peer one
    of the follower's) is what a fixed sleep guessed at, beside a busy core too."""
    if shutil.which("ss") is None:      # iproute2 missing: a guess instead of a sight
        time.sleep(30)
        return follower.poll() is None
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and follower.poll() is None:
        listing = subprocess.run(["ss", "-x", "-H", "state", "established", "src", socket_path],
                                 capture_output=True, text=True).stdout
        peers = {fields[-1] for fields in (line.split() for line in listing.splitlines()) if fields}
        if peers & _group_socket_inodes(follower.pid):
            time.sleep(2)  # its subscription and its histories' registration follow at once
            return True
        time.sleep(0.5)
    return False


def no_op_shown_whole(shown: list[str], deployment: str) -> bool:
    """True if fprime-cli printed a NO_OP's dispatch, handling and completion one after another
    (what it printed before it had subscribed may lack the first)."""
    mine = [line for line in shown if f"{deployment}.cmdDisp." in line]
    for i in range(1, len(mine) - 1):
        if ".NoOpReceived" in mine[i] and ".OpCodeDispatched" in mine[i - 1]:
            opcode = mine[i - 1].split("Opcode ")[1].split()[0]
            if ".OpCodeCompleted" in mine[i + 1] and f"Opcode {opcode} completed" in mine[i + 1]:
                return True
    return False


def test_printed_fprime_cli_commands_work_as_printed_and_events_miss_nothing(tmp_path):
    # Guards, not paces: beside a busy core each fprime-cli process takes seconds to start.
    launcher, lines = launch(tmp_path, "Sim", "--duration", "900")
    try:
        report = "".join(lines)
        assert "GDS running on 127.0.0.1:" in report, report + launcher.stderr.read()
        commands = printed_commands(lines)
        assert set(commands) >= {"watch the events (Ctrl-C ends it)", "send Rce.cmdDisp.CMD_NO_OP",
                                 "send Hbs.cmdDisp.CMD_NO_OP", "watch the telemetry"}, report
        events_out = tmp_path / "events.txt"
        with open(events_out, "w") as out:
            events = pasted(commands["watch the events (Ctrl-C ends it)"], stdout=out,
                            stderr=subprocess.STDOUT, start_new_session=True)
        publisher = commands["watch the events (Ctrl-C ends it)"].split("ipc://")[-1].split()[0]
        try:
            assert wait_subscribed(events, publisher, 300), events_out.read_text()
            # Each NO_OP's three events, in order, including the OpCodeCompleted that shares
            # its command's instant: fprime-cli shows only events later than the last shown.
            deadline = time.monotonic() + 300
            while time.monotonic() < deadline:
                for name in ("send Rce.cmdDisp.CMD_NO_OP", "send Hbs.cmdDisp.CMD_NO_OP"):
                    sent = pasted(commands[name], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                  text=True)
                    output = sent.communicate(timeout=120)[0]
                    assert sent.returncode == 0, output
                time.sleep(5)
                shown = events_out.read_text(errors="replace").splitlines()
                if all(no_op_shown_whole(shown, d) for d in ("Rce", "Hbs")):
                    break
            shown = events_out.read_text(errors="replace").splitlines()
            assert all(no_op_shown_whole(shown, d) for d in ("Rce", "Hbs")), "\n".join(shown)
        finally:
            os.killpg(events.pid, signal.SIGINT)
            events.wait(120)
        channels_out = tmp_path / "channels.txt"
        with open(channels_out, "w") as out:
            channels = pasted(commands["watch the telemetry"], stdout=out,
                              stderr=subprocess.STDOUT, start_new_session=True)
        try:
            assert wait_for_text(channels_out, ["Rce."], 180), channels_out.read_text()
        finally:
            os.killpg(channels.pid, signal.SIGINT)
            channels.wait(120)
        # A launcher killed outright leaves no GDS behind: its port is free again.
        port = int(report.split("GDS running on 127.0.0.1:")[1].split()[0])
        assert ports.listening(port)
        launcher.kill()
        launcher.wait()
        deadline = time.monotonic() + 30
        while ports.listening(port) and time.monotonic() < deadline:
            time.sleep(0.5)
        assert not ports.listening(port)
    finally:
        stop(launcher)


def ignores_sigint(pid: int) -> bool:
    with open(f"/proc/{pid}/status") as status:
        mask = next(line for line in status if line.startswith("SigIgn:")).split()[1]
    return bool(int(mask, 16) & (1 << (signal.SIGINT - 1)))


def test_a_launcher_started_with_sigint_ignored_still_stops_its_gds_on_sigint(tmp_path):
    # As from a shell's `&`: the launcher handles SIGINT itself, and the GDS it starts does too
    # (an inherited "ignore" would leave a GDS that neither stops nor dies with the launcher).
    launcher, lines = launch(tmp_path, "Sim", "--duration", "600",
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        report = "".join(lines)
        assert "GDS running on 127.0.0.1:" in report, report + launcher.stderr.read()
        gds = [int(pid) for pid in filter(str.isdigit, os.listdir("/proc"))
               if _ppid(int(pid)) == launcher.pid]
        assert gds and not any(ignores_sigint(pid) for pid in gds)
        launcher.send_signal(signal.SIGINT)
        assert launcher.wait(60) == 0
        assert all(_ppid(pid) is None for pid in gds)   # gone, none of them orphaned
    finally:
        stop(launcher)


def _ppid(pid: int) -> int | None:
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return int(stat.read().rsplit(")", 1)[1].split()[1])
    except (FileNotFoundError, ProcessLookupError):
        return None


@pytest.fixture
def held_port():
    """A loopback port some other program listens on."""
    with socket.socket() as s:
        s.bind((ports.LOOPBACK, 0))
        s.listen()
        yield s.getsockname()[1]


@pytest.mark.parametrize("option", ["--port", "--gui-port"])
def test_a_taken_port_is_named_and_no_session_is_claimed(tmp_path, held_port, option):
    launcher, lines = launch(tmp_path, "Rce", "--gui", "html", option, str(held_port))
    launcher.wait(60)
    stderr = launcher.stderr.read()
    assert launcher.returncode == 1
    assert "GDS running" not in "".join(lines) and "web UI" not in "".join(lines)
    assert f"port {held_port} on 127.0.0.1 is in use by pid {os.getpid()}" in stderr
    assert f"kill -INT {os.getpid()}" in stderr


def test_the_gds_own_failure_is_reported_and_nothing_is_left_running(tmp_path):
    # fprime-gds launches an application that does not stay up: it reports that and exits.
    session = GdsSession("Rce", workdir=tmp_path, extra_gds_args=["--app", "/bin/false"])
    with pytest.raises(GdsStartError) as error:
        session.start()
    assert "fprime-gds exited with code 1" in str(error.value)
    assert "/bin/false stopped with code 1" in str(error.value)
    assert session.gds is None and not ports.listening(session.port)


def test_a_port_taken_after_it_was_chosen(tmp_path, held_port, monkeypatch):
    # Another program binds the port between the check and the GDS's bind: the GDS's own
    # error says so; with automatic ports the session takes other ones and starts.
    monkeypatch.setattr(ports, "listening", lambda port: False)
    session = GdsSession("Rce", workdir=tmp_path / "explicit", port=held_port, launch_app=False)
    with pytest.raises(GdsStartError) as error:
        session.start()
    assert "Address already in use" in str(error.value)
    chosen = iter([held_port])
    monkeypatch.setattr("Ground.session.free_port", lambda: next(chosen, None) or ports.free_port())
    session = GdsSession("Rce", workdir=tmp_path / "auto", launch_app=False)
    assert session.port == held_port
    try:
        session.start()
        assert session.port != held_port
        assert ports.listens_in_session(session.port, session.gds.pid)
    finally:
        session.stop()


def test_listener_ownership_is_read_from_the_process_session():
    holder = subprocess.Popen(
        [sys.executable, "-c", "import socket, sys, time; s = socket.socket(); "
         "s.bind(('127.0.0.1', 0)); s.listen(); print(s.getsockname()[1], flush=True); "
         "time.sleep(60)"], stdout=subprocess.PIPE, text=True, start_new_session=True)
    try:
        port = int(holder.stdout.readline())
        assert ports.listens_in_session(port, holder.pid)
        assert not ports.listens_in_session(port, os.getsid(0))
        assert ports.listeners(port) == [holder.pid]
    finally:
        holder.kill()
        holder.wait()


def test_two_sessions_on_one_machine_do_not_collide(tmp_path):
    first, first_lines = launch(tmp_path, "Rce", "--duration", "120")
    try:
        second, second_lines = launch(tmp_path, "Rce", "--duration", "120", "--gui", "html")
        try:
            reports = ["".join(first_lines), "".join(second_lines)]
            assert all("GDS running on 127.0.0.1:" in r for r in reports), reports
            port_of = [r.split("GDS running on 127.0.0.1:")[1].split()[0] for r in reports]
            folder_of = [r.split("session files and logs: ")[1].split()[0] for r in reports]
            assert port_of[0] != port_of[1] and folder_of[0] != folder_of[1]
            # The web UI it names is its own GDS's, serving this session's dictionary.
            url = reports[1].split("web UI: ")[1].split()[0]
            with urllib.request.urlopen(url + "dictionary/commands", timeout=30) as response:
                assert response.status == 200 and b"Rce.cmdDisp.CMD_NO_OP" in response.read()
        finally:
            stop(second)
    finally:
        stop(first)


def test_a_deployment_that_dies_ends_the_session_with_an_error(tmp_path):
    launcher, lines = launch(tmp_path, "Rce", "--duration", "120")
    try:
        report = "".join(lines)
        assert "GDS running on 127.0.0.1:" in report, report + launcher.stderr.read()
        port = report.split("GDS running on 127.0.0.1:")[1].split()[0]
        deployment = [pid for pid in ports.process_ids()
                      if "Deployment.Rce" in ports.describe(pid) and f"-p {port}" in ports.describe(pid)]
        assert len(deployment) == 1
        os.kill(deployment[0], signal.SIGKILL)
        assert launcher.wait(60) == 1
        stderr = launcher.stderr.read()
        assert "error: fprime-gds ended by itself" in stderr and "Rce.log" in stderr
    finally:
        stop(launcher)
