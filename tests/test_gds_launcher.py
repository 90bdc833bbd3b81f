"""`python -m Ground.gds` in F Prime's standard mode: fprime-gds -d build-artifacts/Rce launches
the deployment itself, and fprime-cli, pointed as the launcher says, commands it."""
import re
import subprocess
import sys
import time
from pathlib import Path

from Ground.session import free_port

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent


def test_launcher_session_answers_fprime_cli(tmp_path):
    launcher = subprocess.Popen(
        [sys.executable, "-m", "Ground.gds", "Rce", "--duration", "60", "--port", str(free_port()),
         "--logs", str(tmp_path)], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True)
    try:
        lines = []
        while not any("command-send" in line for line in lines):
            line = launcher.stdout.readline()
            assert line, "launcher ended early:\n" + "".join(lines)
            lines.append(line)
        hint = next(line for line in lines if "command-send" in line)
        connection = re.search(r"(--dictionary \S+ --zmq-transport \S+ \S+)", hint).group(1).split()
        listener = subprocess.Popen([str(BIN / "fprime-cli"), "events", *connection,
                                     "-s", "from the launcher test", "-t", "20"],
                                    stdout=subprocess.PIPE, text=True)
        time.sleep(3)
        deadline = time.monotonic() + 30
        while listener.poll() is None and time.monotonic() < deadline:
            subprocess.run([str(BIN / "fprime-cli"), "command-send", "Rce.cmdDisp.CMD_NO_OP_STRING",
                            "--arguments", "from the launcher test", *connection],
                           check=True, capture_output=True, timeout=30)
            try:
                out, _ = listener.communicate(timeout=3)
                break
            except subprocess.TimeoutExpired:
                continue
        else:
            out = ""
        assert "Received a NO-OP string=from the launcher test" in out
    finally:
        launcher.terminate()
        launcher.wait(30)
