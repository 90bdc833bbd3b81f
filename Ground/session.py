"""A live ground session: the real fprime-gds on loopback and a Python deployment.

Used by the launcher (`python -m Ground.gds`) and by the integration tests.
The GDS either launches the deployment itself from build-artifacts (F Prime's
convention, `fprime-gds -d build-artifacts/<Deployment>`) or runs with `-n` while
the session starts and restarts the deployment process (tests that reboot it).
"""
from __future__ import annotations

import configparser
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from Fw.model import PROJECT_ROOT
from Fw.settings import load_settings
from Ground.build import ARTIFACTS, build, dictionary_path, executable_path

LOOPBACK = "127.0.0.1"


def free_port() -> int:
    with socket.socket() as s:
        s.bind((LOOPBACK, 0))
        return s.getsockname()[1]


def _listening(port: int) -> bool:
    """True if something listens on the loopback TCP port (read from /proc, without connecting:
    a probe connection would be taken by the GDS for the flight side)."""
    want = f"{port:04X}"
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if fields[1].rsplit(":", 1)[1] == want and fields[3] == "0A":
                return True
    return False


class GdsSession:
    def __init__(self, deployment: str, *, workdir: Path, framing: str | None = None,
                 port: int | None = None, gui: str = "none", launch_app: bool = True,
                 acceleration: float | None = None, gui_port: int | None = None,
                 dictionary: Path | None = None, extra_gds_args: list[str] | None = None):
        settings = load_settings()
        self.deployment = deployment
        self.workdir = Path(workdir)
        self.framing = framing or settings.get("gds", "framing")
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

    def start(self, timeout: float = 30.0) -> "GdsSession":
        build([self.deployment], quiet=True)
        for d in (self.workdir, self.logs, self.files, self.storage):
            d.mkdir(parents=True, exist_ok=True)
        self._write_settings()
        out = open(self.workdir / "gds.out", "wb")
        self.gds = subprocess.Popen(self.gds_command(), cwd=self.workdir, env=self.env(),
                                    stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
        deadline = time.monotonic() + timeout
        while not _listening(self.port):
            if self.gds.poll() is not None:
                raise RuntimeError(f"fprime-gds exited with {self.gds.returncode}: "
                                   f"{(self.workdir / 'gds.out').read_text()[-2000:]}")
            if time.monotonic() > deadline:
                self.stop()
                raise RuntimeError("fprime-gds did not start listening in time")
            time.sleep(0.1)
        return self

    # --------------------------------------------------------- the deployment
    def start_deployment(self, name: str | None = None) -> subprocess.Popen:
        name = name or self.deployment
        out = open(self.workdir / f"{name}.out", "ab")
        app = subprocess.Popen([str(executable_path(name)), "-p", str(self.port), "-a", LOOPBACK],
                               env=self.env(), stdout=out, stderr=subprocess.STDOUT,
                               start_new_session=True)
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
        if self.gds is not None and self.gds.poll() is None:
            # The GDS runs its pieces as children of its own session: end them all.
            try:
                os.killpg(self.gds.pid, signal.SIGINT)
                self.gds.wait(10)
            except (subprocess.TimeoutExpired, ProcessLookupError):
                try:
                    os.killpg(self.gds.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                self.gds.wait()
        self.gds = None

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()

    def cli_hint(self) -> str:
        return (f"fprime-cli channels --dictionary {self.dictionary} "
                f"--zmq-transport {self.zmq_in} {self.zmq_out}\n"
                f"fprime-cli command-send {self.deployment}.cmdDisp.CMD_NO_OP "
                f"--dictionary {self.dictionary} --zmq-transport {self.zmq_in} {self.zmq_out}")
