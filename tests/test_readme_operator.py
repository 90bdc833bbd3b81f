"""The README's operator walkthrough, run as written against a live session: the fprime-cli
commands for both deployments, then a sequence compiled with fprime-seqgen, uplinked to /seq/
and run with CS_RUN ... BLOCK."""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

from tests.test_gds_launcher import launch, no_venv_env, stop, wait_for_text, wait_subscribed

ROOT = Path(__file__).resolve().parent.parent
FOLLOWERS = ("events $GDS", "channels $GDS")   # commands that run until Ctrl-C


def readme_block(heading: str) -> list[str]:
    section = (ROOT / "README.md").read_text().split(f"### {heading}\n", 1)[1].split("\n#", 1)[0]
    block = re.search(r"```\n(.*?)\n```", section, re.S).group(1)
    return [line for line in block.splitlines() if line.strip()]


def as_written(line: str) -> str:
    """The line as the README writes it, with `.venv/bin/` this run's venv (the same folder
    on a clone that ran run.py)."""
    return line.replace(".venv/bin/", f"{Path(sys.executable).parent}/")


def test_readme_operator_walkthrough_works_as_written(tmp_path):
    commanding = readme_block("Commanding with fprime-cli")
    sequence = readme_block("Running a sequence live")
    assert commanding[0].startswith("S=") and commanding[1].startswith("GDS=")
    # The shell the commands run in: the clone's layout (the README runs from its top folder),
    # in a scratch folder so fprime-cli's logs and the compiled sequence stay out of the clone.
    work = tmp_path / "shell"
    work.mkdir()
    for name in ("build-artifacts", "Sequences"):
        (work / name).symlink_to(ROOT / name)
    # The session's ZeroMQ sockets live under its logs folder, whose path must stay short
    # (107 bytes): a parallel worker's tmp_path (.../popen-gw2/test_readme_operator_walkthrou0/)
    # is too deep for it.
    logs = Path(tempfile.mkdtemp(prefix="readme-gds-"))
    launcher, lines = launch(logs, "Sim", "--duration", "900")
    followers = []
    try:
        report = "".join(lines)
        assert "session files and logs: " in report, report + launcher.stderr.read()
        folder = report.split("session files and logs: ")[1].split()[0]
        preamble = f"S={folder}\n{commanding[1]}\n"

        def run(line: str, **kw):
            return subprocess.Popen(["bash", "-c", preamble + as_written(line)], cwd=work,
                                    env=no_venv_env(), **kw)

        outputs = {}
        for line in commanding[2:]:
            follower = next((f for f in FOLLOWERS if f in line), None)
            if follower:
                outputs[follower] = work / f"{follower.split()[0]}.txt"
                with open(outputs[follower], "w") as out:
                    followers.append(run(line, stdout=out, stderr=subprocess.STDOUT,
                                         start_new_session=True))
                assert wait_subscribed(followers[-1], f"{folder}/zmq-out", 300), \
                    outputs[follower].read_text()  # before the commands that follow
                continue
            done = run(line, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            out = done.communicate(timeout=180)[0]
            assert done.returncode == 0, f"{line}\n{out}"
        events = outputs["events $GDS"]
        assert wait_for_text(events, ["Rce.cmdDisp.NoOpReceived",
                                      "Hbs.cmdDisp.NoOpStringReceived", "hello HBS"], 180), \
            events.read_text()
        assert wait_for_text(outputs["channels $GDS"], ["Rce."], 180)
        for line in sequence:
            done = run(line, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            out = done.communicate(timeout=180)[0]
            assert done.returncode == 0, f"{line}\n{out}"
        assert (Path(folder) / "storage" / "Rce" / "seq" / "checkout.bin").exists()
        # CS_RUN ... BLOCK completes when the sequence has ended.
        assert wait_for_text(events, ["Rce.cmdSeq.CS_SequenceComplete",
                                      "Hbs.cmdDisp.NoOpStringReceived (", "string=checkout"], 300), \
            events.read_text()
        shown = events.read_text().splitlines()
        complete = next(i for i, line in enumerate(shown) if "CS_SequenceComplete" in line)
        assert any("Rce.cmdDisp.OpCodeCompleted" in line for line in shown[complete:])
    finally:
        for follower in followers:
            os.killpg(follower.pid, signal.SIGINT)
            follower.wait(120)
        stop(launcher)
        shutil.rmtree(logs, ignore_errors=True)
