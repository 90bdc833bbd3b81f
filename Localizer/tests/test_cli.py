"""The command line: match on files (JSON out), clear errors, dispatch to the onboard program."""

import json
import math
import subprocess
import sys
import types
from pathlib import Path

import pytest

from Localizer.__main__ import main
from Localizer.mappackage import save_map_package
from Localizer.orthoio import load_orthomosaic, save_orthomosaic

ROOT = Path(__file__).resolve().parents[2]


def test_match_cli_json(tmp_path, rocky_case, capsys):
    save_map_package(tmp_path / "map.lmap", rocky_case.orbital)
    save_orthomosaic(tmp_path / "ortho.npz", rocky_case.ortho)
    back = load_orthomosaic(tmp_path / "ortho.npz")
    assert back.sun == rocky_case.ortho.sun and back.latitude_deg == rocky_case.ortho.latitude_deg
    rc = main(["match", "--map", str(tmp_path / "map.lmap"), "--ortho", str(tmp_path / "ortho.npz"),
               "--prior", *map(str, rocky_case.prior), "--out", str(tmp_path / "r.json"),
               "-o", "dem_weight=0.5"])
    assert rc == 0
    out = json.loads((tmp_path / "r.json").read_text())
    assert math.hypot(out["easting"] - rocky_case.truth[0], out["northing"] - rocky_case.truth[1]) < 0.3
    assert out["ambiguous"] is False and out["method"] == "census" and "surface" not in out


def test_match_cli_subprocess_reports_corrupt_package(tmp_path, rocky_case):
    save_orthomosaic(tmp_path / "ortho.npz", rocky_case.ortho)
    save_map_package(tmp_path / "map.lmap", rocky_case.orbital)
    data = (tmp_path / "map.lmap").read_bytes()
    (tmp_path / "map.lmap").write_bytes(data[: len(data) // 3])
    p = subprocess.run([sys.executable, "-m", "Localizer", "match", "--map", str(tmp_path / "map.lmap"),
                        "--ortho", str(tmp_path / "ortho.npz"), "--prior", "0", "0"],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    assert "error:" in p.stderr and "truncated" in p.stderr and "Traceback" not in p.stderr


def test_localize_dispatches_to_onboard(monkeypatch):
    seen = {}
    fake = types.ModuleType("Localizer.onboard")
    fake.main = lambda argv: seen.setdefault("argv", argv) and 0
    monkeypatch.setitem(sys.modules, "Localizer.onboard", fake)
    import Localizer
    monkeypatch.setattr(Localizer, "onboard", fake, raising=False)
    assert main(["localize", "--input", "x.json"]) == 0
    assert seen["argv"] == ["--input", "x.json"]


def test_unknown_command():
    assert main(["frobnicate"]) == 2
