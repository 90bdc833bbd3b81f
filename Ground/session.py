"""A live ground session: the real fprime-gds on loopback and a Python deployment.

Used by the launcher (`python -m Ground.gds`) and by the integration tests.
The GDS either launches the deployment itself from build-artifacts (F Prime's
convention, `fprime-gds -d build-artifacts/<Deployment>`) or runs with `-n` while
the session starts and restarts the deployment process (tests that reboot it).
"""
from __future__ import annotations

import configparser
import ctypes
import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from Fw.model import PROJECT_ROOT
from Fw.settings import load_settings
from Ground import ports
from Ground.build import ARTIFACTS, build, dictionary_path, executable_path
from Ground.ports import LOOPBACK, free_port


class GdsStartError(RuntimeError):
    """The GDS session could not be started; the message says why (the GDS's own error)."""


class PortTaken(GdsStartError):
    """A port the session needs is held by another process."""


# What fprime-gds (4.4.x) prints once every process it launched has stayed up.
_GDS_READY = "F prime is now running"


try:   # loaded here: a forked child must not import before it execs
    _PRCTL = ctypes.CDLL(None, use_errno=True).prctl
except (OSError, AttributeError):   # not Linux
    _PRCTL = None
_PR_SET_PDEATHSIG = 1


def _die_with_parent(signum: int):
    """For a child process: ask Linux to send it signum when the launcher (or test run) dies,
    so a killed launcher leaves nothing behind. The GDS gets SIGINT, on which it stops the
    processes it launched itself (on SIGTERM it would leave them running). SIGINT is handled
    again in the child: a launcher started with it ignored (from a shell's `&`, or a pytest-xdist
    worker) would pass that on, and a GDS that ignores SIGINT neither stops on `stop()` nor dies
    with its parent."""
    def preexec() -> None:
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        if _PRCTL is not None:
            _PRCTL(_PR_SET_PDEATHSIG, signum)
    return preexec


def gds_errors(output: str) -> str:
    """The lines of fprime-gds's output that say what went wrong (not its usage text)."""
    lines = output.splitlines()
    wanted = [line for line in lines
              if line.startswith(("[ERROR]", "    [LOG]")) or "due to error" in line]
    return "\n".join(wanted or lines[-20:]).strip()


class GdsSession:
    def __init__(self, deployment: str, *, workdir: Path, framing: str | None = None,
                 port: int | None = None, gui: str = "none", launch_app: bool = True,
                 acceleration: float | None = None, gui_port: int | None = None,
                 dictionary: Path | None = None, extra_gds_args: list[str] | None = None):
        settings = load_settings()
        self.deployment = deployment
        self.workdir = Path(workdir)
        self.framing = framing or settings.get("gds", "framing")
        # Ports not given are the kernel's free choice, so sessions on one machine never meet.
        self.auto_ports = not port and not gui_port
        self.port = port or free_port()
        self.gui = gui
        self.gui_port = gui_port or (free_port() if gui != "none" else None)
        self.launch_app = launch_app
        self.acceleration = acceleration or settings.get("runtime", "acceleration")
        self.dictionary = Path(dictionary) if dictionary else dictionary_path(deployment)
        self.extra_gds_args = list(extra_gds_args or [])
        self.zmq_in = f"ipc://{self.workdir / 'zmq-in'}"
        self.zmq_out = f"ipc://{self.workdir / 'zmq-out'}"
        self.logs = self.workdir / "logs"
        self.files = self.workdir / "files"
        self.storage = self.workdir / "storage"
        self.settings_file = self.workdir / "settings.ini"
        self.gds: subprocess.Popen | None = None
        self.apps: dict[str, subprocess.Popen] = {}

    # ---------------------------------------------------------------- set-up
    def _write_settings(self) -> None:
        """The project's settings with this session's link, so the deployment the GDS launches
        (which only gets -p and -a) uses the same framing and storage."""
        parser = configparser.ConfigParser(interpolation=None, inline_comment_prefixes=(";", "#"))
        parser.read(PROJECT_ROOT / "settings.ini")
        parser["gds"]["framing"] = self.framing
        parser["gds"]["port"] = str(self.port)
        parser["runtime"]["acceleration"] = str(self.acceleration)
        parser["storage"]["root"] = str(self.storage)
        parser["storage"]["gds_logs"] = str(self.logs)
        tmp = self.settings_file.with_suffix(".tmp")
        with open(tmp, "w") as f:
            parser.write(f)
        os.replace(tmp, self.settings_file)

    def env(self) -> dict[str, str]:
        env = dict(os.environ)
        env["FSW_SETTINGS"] = str(self.settings_file)
        return env

    def gds_command(self) -> list[str]:
        exe = str(Path(sys.executable).parent / "fprime-gds")
        cmd = [exe, "--ip-address", LOOPBACK, "--ip-port", str(self.port),
               "--framing-selection", self.framing, "--gui", self.gui,
               "--zmq-transport", self.zmq_in, self.zmq_out,
               "-l", str(self.logs), "--log-directly",
               "--file-storage-directory", str(self.files)]
        if self.launch_app:
            cmd += ["-d", str(ARTIFACTS / self.deployment)]
        else:
            cmd += ["-n", "--dictionary", str(self.dictionary)]
        if self.gui != "none":
            cmd += ["--gui-addr", LOOPBACK, "--gui-port", str(self.gui_port), "--skip-browser-open"]
        return cmd + self.extra_gds_args

    def start(self, timeout: float = 120.0) -> "GdsSession":
        """Builds, starts fprime-gds and returns once it is healthy: every process it launched
        stayed up, the flight link's listener (and the web UI's) is its own child, and the
        deployment it launched has connected. Otherwise raises GdsStartError with the GDS's
        own error, leaving nothing running."""
        build([self.deployment], quiet=True)
        for d in (self.workdir, self.logs, self.files, self.storage):
            d.mkdir(parents=True, exist_ok=True)
        self._check_ipc_paths()
        attempts = 3 if self.auto_ports else 1
        for attempt in range(attempts):
            try:
                return self._start_once(timeout)
            except PortTaken:
                # A free port taken by someone else between our choice and the GDS's bind.
                if attempt + 1 == attempts:
                    raise
                self.port = free_port()
                self.gui_port = free_port() if self.gui != "none" else None
        raise AssertionError("unreachable")

    def _check_ipc_paths(self) -> None:
        longest = max(len(self.zmq_in), len(self.zmq_out)) - len("ipc://")
        if longest > 107:
            raise GdsStartError(f"the session folder {self.workdir} is too deep for a ZeroMQ "
                                f"socket path ({longest} > 107 bytes): use a shorter --logs folder")

    def _check_ports_free(self) -> None:
        taken = [p for p in (self.port, self.gui_port) if p is not None and ports.listening(p)]
        if taken:
            raise PortTaken("; ".join(ports.who_holds(p) for p in taken)
                            + ". Leave out --port/--gui-port to use free ports.")

    def _start_once(self, timeout: float) -> "GdsSession":
        self._check_ports_free()
        self._write_settings()
        output = self.workdir / "gds.out"
        env = self.env()
        env["PYTHONUNBUFFERED"] = "1"   # the GDS's progress lines reach gds.out as printed
        with open(output, "wb") as out:
            self.gds = subprocess.Popen(self.gds_command(), cwd=self.workdir, env=env,
                                        stdout=out, stderr=subprocess.STDOUT,
                                        start_new_session=True,
                                        preexec_fn=_die_with_parent(signal.SIGINT))
        deadline = time.monotonic() + timeout
        while True:
            missing = self._not_ready(output)
            if not missing:
                return self
            if self.gds.poll() is not None:
                code = self.gds.returncode
                self.stop()
                text = output.read_text(errors="replace")
                error = PortTaken if "Address already in use" in text else GdsStartError
                raise error(f"fprime-gds exited with code {code}:\n{gds_errors(text)}\n"
                            f"(all of its output: {output})")
            if time.monotonic() > deadline:
                self.stop()
                raise GdsStartError(f"fprime-gds was not ready after {timeout:.0f} s: "
                                    f"{'; '.join(missing)} (its output: {output})")
            time.sleep(0.1)

    def _not_ready(self, output: Path) -> list[str]:
        """What is still missing before the session is healthy (empty when it is)."""
        if _GDS_READY not in output.read_text(errors="replace"):
            return ["it has not reported all its processes running"]
        missing = []
        session = self.gds.pid
        if not ports.listens_in_session(self.port, session):
            missing.append(f"its flight-link listener on {LOOPBACK}:{self.port} is not up")
        if self.gui_port is not None and not ports.listens_in_session(self.gui_port, session):
            missing.append(f"its web UI on {LOOPBACK}:{self.gui_port} is not up")
        if self.launch_app and not ports.connected_in_session(self.port, session):
            missing.append(f"the {self.deployment} deployment has not connected")
        return missing

    # --------------------------------------------------------- the deployment
    def start_deployment(self, name: str | None = None) -> subprocess.Popen:
        name = name or self.deployment
        with open(self.workdir / f"{name}.out", "ab") as out:
            app = subprocess.Popen(
                [str(executable_path(name)), "-p", str(self.port), "-a", LOOPBACK],
                env=self.env(), stdout=out, stderr=subprocess.STDOUT, start_new_session=True,
                preexec_fn=_die_with_parent(signal.SIGTERM))
        self.apps[name] = app
        return app

    def stop_deployment(self, name: str | None = None, timeout: float = 10.0) -> None:
        app = self.apps.pop(name or self.deployment, None)
        if app is not None and app.poll() is None:
            app.send_signal(signal.SIGTERM)
            try:
                app.wait(timeout)
            except subprocess.TimeoutExpired:
                app.kill()
                app.wait()

    def stop(self) -> None:
        for name in list(self.apps):
            self.stop_deployment(name)
        if self.gds is None:
            return
        if self.gds.poll() is None:
            # SIGINT, as Ctrl-C in its terminal: the GDS stops the processes it launched.
            try:
                os.killpg(self.gds.pid, signal.SIGINT)
                self.gds.wait(15)
            except (subprocess.TimeoutExpired, ProcessLookupError):
                pass
        # Whatever of its process group outlived it (a GDS that crashed stops nothing).
        try:
            os.killpg(self.gds.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        self.gds.wait()
        self.gds = None

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()

    # ------------------------------------------------------------- fprime-cli
    def cli_connection(self) -> list[str]:
        """fprime-cli's options that reach this session: the deployment folder (as for a C++
        project; fprime-cli finds the dictionary in its dict/) and this session's ZeroMQ
        sockets."""
        if self.dictionary == dictionary_path(self.deployment):
            where = ["-d", str(ARTIFACTS / self.deployment)]
        else:
            where = ["--dictionary", str(self.dictionary)]
        return where + ["--zmq-transport", self.zmq_in, self.zmq_out]

    def cli_examples(self) -> list[tuple[str, list[str]]]:
        """(what it does, argv) of fprime-cli commands that work on this session as they are:
        the venv's fprime-cli by its path (no activated venv needed), and a NO_OP for every
        command dispatcher the dictionary has (Rce.cmdDisp and Hbs.cmdDisp for Sim)."""
        cli = Path(sys.executable).parent / "fprime-cli"
        cli = str(cli) if cli.exists() else (shutil.which("fprime-cli") or "fprime-cli")
        connection = self.cli_connection()
        commands = json.loads(self.dictionary.read_text())["commands"]
        no_ops = [c["name"] for c in commands if c["name"].rsplit(".", 1)[-1] == "CMD_NO_OP"]
        examples = [("watch the events (Ctrl-C ends it)", [cli, "events", *connection])]
        examples += [(f"send {name}", [cli, "command-send", name, *connection])
                     for name in no_ops]
        examples.append(("watch the telemetry", [cli, "channels", *connection]))
        return examples

    def cli_hint(self) -> str:
        """The examples as lines to paste into a shell: a comment, then the command."""
        return "\n".join(f"# {what}\n{shlex.join(argv)}" for what, argv in self.cli_examples())
