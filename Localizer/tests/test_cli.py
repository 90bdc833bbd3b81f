"""The command line: match on files (JSON out), clear errors, dispatch to the onboard program."""

import json
import math
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from Localizer.__main__ import main
from Localizer.mappackage import save_map_package
from Localizer.orthoio import load_orthomosaic, save_orthomosaic
from Localizer.tests.inprocess import python_m as _cli_in_process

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


# --- every CLI error is one line "error: ..." with exit 2 (issue 14, item 7) -----------------------------

@pytest.fixture(scope="module")
def files(tmp_path_factory, rocky_case):
    d = tmp_path_factory.mktemp("cli")
    save_map_package(d / "map.lmap", rocky_case.orbital)  # the session's make_case("rocky", 11), only read
    save_orthomosaic(d / "ortho.npz", rocky_case.ortho)
    return d, [str(x) for x in rocky_case.prior]


def _cli(args, **kw) -> subprocess.CompletedProcess:
    """``python -m ARGS`` in a real process (start-up, ``__main__`` and exit status as a user gets them)."""
    return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=120, **kw)


def _one_line_error(p: subprocess.CompletedProcess, *needles: str) -> None:
    assert p.returncode == 2, p.stderr
    assert p.stderr.startswith("error: ") and p.stderr.count("\n") == 1, p.stderr
    assert "Traceback" not in p.stderr
    for n in needles:
        assert n in p.stderr, p.stderr


def test_bad_option_value_names_the_option(files):
    d, prior = files
    p = _cli_in_process(["Localizer", "match", "--map", str(d / "map.lmap"), "--ortho", str(d / "ortho.npz"),
                         "--prior", *prior, "-o", "dem_weight=abc"])
    _one_line_error(p, "dem_weight", "'abc'")
    p = _cli_in_process(["Localizer", "match", "--map", str(d / "map.lmap"), "--ortho", str(d / "ortho.npz"),
                         "--prior", *prior, "-o", "no_such=1"])
    _one_line_error(p, "no_such")
    p = _cli_in_process(["Localizer", "match", "--map", str(d / "map.lmap"), "--ortho", str(d / "ortho.npz"),
                         "--prior", *prior, "-o", "dem_weight"])
    _one_line_error(p, "key=value")


def test_wrong_file_kind_for_ortho(files, tmp_path):
    d, prior = files
    (tmp_path / "x.json").write_text("{}")
    np.save(tmp_path / "a.npy", np.zeros(3))
    for f, needle in ((d / "map.lmap", "is a map package; give it to --map"), (tmp_path / "x.json", "JSON"),
                      (tmp_path / "a.npy", "single NumPy array")):
        p = _cli_in_process(["Localizer", "match", "--map", str(d / "map.lmap"), "--ortho", str(f),
                             "--prior", *prior])
        _one_line_error(p, needle)
        assert "pickle" not in p.stderr


def test_broken_pipe_prints_no_traceback(files):
    d, prior = files
    p = subprocess.run(f"{sys.executable} -m Localizer match --map {d / 'map.lmap'} --ortho {d / 'ortho.npz'} "
                       f"--prior {prior[0]} {prior[1]} --surface | head -c 10 > /dev/null; "
                       "echo status=${PIPESTATUS[0]} >&2", shell=True, executable="/bin/bash", cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert "Traceback" not in p.stderr and "BrokenPipeError" not in p.stderr
    assert "status=2" in p.stderr and "error: the output pipe was closed" in p.stderr


def test_output_option_is_spelt_like_localize_with_out_as_alias(files, tmp_path):
    d, prior = files
    base = ["Localizer", "match", "--map", str(d / "map.lmap"), "--ortho", str(d / "ortho.npz"), "--prior", *prior]
    for spelling, run in (("--output", _cli), ("--out", _cli_in_process)):  # a real process for one of them
        p = run(base + [spelling, str(tmp_path / f"{spelling[2:]}.json")])
        assert p.returncode == 0, p.stderr
        assert json.loads((tmp_path / f"{spelling[2:]}.json").read_text())["method"] == "census"
    _one_line_error(_cli_in_process(base + ["--output", str(tmp_path)]), "names a directory")
    _one_line_error(_cli_in_process(base + ["--output", str(tmp_path / "missing" / "r.json")]), "does not exist")
    assert not (tmp_path / "missing").exists()


@pytest.mark.parametrize("args,needle", [
    (["Localizer", "match"], "required"),
    (["Localizer", "match", "--map", "m", "--ortho", "o", "--prior", "1", "x"], "invalid float"),
    (["Localizer", "match", "--map", "nope.lmap", "--ortho", "o.npz", "--prior", "1", "2"], "not found"),
    (["Localizer", "localize"], "required"),
    (["Localizer", "localize", "in.json"], "--output"),
    (["Localizer", "frobnicate"], "unknown command"),
    (["Localizer"], "no command"),
    (["Localizer.mapprep", "--appearance", "a.tif"], "required"),
    (["Localizer.bench", "--per-kind", "x"], "invalid int"),
    (["Localizer.example"], "required"),
    (["Localizer.stereo.radiometry", "fit"], "required"),
])
def test_usage_errors_are_one_line(args, needle):
    p = _cli_in_process(args)
    assert p.returncode == 2, p.stderr
    assert p.stderr.startswith("error: ") and "Traceback" not in p.stderr, p.stderr
    assert needle in p.stderr


def test_a_usage_error_in_a_real_process_is_one_line_with_status_2():
    """``_cli_in_process`` stands for ``python -m`` in the tests above; this one is the real thing."""
    p = _cli(["Localizer", "match", "--map", "m", "--ortho", "o", "--prior", "1", "x"])
    _one_line_error(p, "invalid float")
