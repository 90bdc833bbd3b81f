"""``python -m Localizer.example DIR`` writes inputs whose README commands work as written (issue 14, item 8)."""
import json
import math
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

from Localizer.onboard import verify_result
from Localizer.tests.inprocess import python_m

ROOT = Path(__file__).resolve().parents[2]


def test_example_files_and_readme_commands_work_as_written(tmp_path):
    d = tmp_path / "example"
    p = python_m(["Localizer.example", str(d)])  # the README's commands below run in real processes
    assert p.returncode == 0, p.stderr
    assert sorted(x.name for x in d.iterdir()) == ["README.md", "input.json", "map.lmap", "ortho.npz", "pano"]
    readme = (d / "README.md").read_text()
    block = re.search(r"```\n(.*?)```", readme, re.S).group(1)
    commands = [line for line in block.splitlines() if line.strip()]
    assert [c.split()[3] for c in commands] == ["match", "localize"]
    truth = [float(x) for x in re.search(r"\*\*([\d.]+) E, ([\d.]+) N\*\*", readme).groups()]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    for cmd in commands:
        argv = shlex.split(cmd)
        assert argv[0] == "python"
        r = subprocess.run([sys.executable, *argv[1:]], cwd=d, env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, (cmd, r.stderr)
    m = json.loads((d / "match.json").read_text())
    res = json.loads((d / "result.json").read_text())
    assert verify_result(res)
    assert math.hypot(m["easting"] - truth[0], m["northing"] - truth[1]) < 0.5 and not m["ambiguous"]
    pos = res["position"]
    assert math.hypot(pos["easting"] - truth[0], pos["northing"] - truth[1]) < 0.5 and not res["ambiguous"]


def test_example_refuses_a_folder_that_is_not_empty(tmp_path):
    (tmp_path / "x").write_text("mine")
    p = python_m(["Localizer.example", str(tmp_path)])
    assert p.returncode == 2 and p.stderr.startswith("error: ") and "not empty" in p.stderr
    assert [x.name for x in tmp_path.iterdir()] == ["x"]
