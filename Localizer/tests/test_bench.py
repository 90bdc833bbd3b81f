"""The benchmarks run end to end in their quick modes and write their JSON and figures."""

import json
import shutil

import pytest

from Localizer.bench import main
from Localizer.benchstats import summarise, targets


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    assert main(["--quick", "--out", str(out)]) == 0
    return out


def test_quick_realistic_benchmark(quick):
    data = json.loads((quick / "bench.json").read_text())
    assert data["config"]["mode"] == "realistic" and data["config"]["cases"] == 4
    assert data["config"]["split"] == "evaluation"
    for s in ("nominal", "hard"):
        for m in ("census", "ncc", "dem"):
            row = data["summary"][s][m]
            assert row["n"] == 2
            assert {"mean_m", "median_m", "p99_m", "max_m", "over_1m", "wrong_flagged", "wrong_unflagged",
                    "uncertainty_coverage_unflagged", "runtime_median_s"} <= set(row)
    assert data["summary"]["nominal"]["census"]["max_m"] < 1.0
    t = data["targets"]["all"]
    assert t["truth_outside"] == 1 and t["wrong_unflagged"] == 0 and set(t["met"]) >= {"no_wrong_unflagged"}
    outside = [r for r in data["records"] if not r["truth_inside"] and r["method"] == "census"]
    assert outside and all(r["ambiguous"] for r in outside)
    tm = data["timing"]
    assert tm["fresh_process"] and tm["census_30m_cpu_median_s"] > 0 and tm["process_peak_rss_mb"] > 50
    lines = (quick / "records.jsonl").read_text().splitlines()
    assert len(lines) == 12  # 4 cases x 3 methods, written as they finished
    for name in ("fig6_error_histogram.png", "fig7_error_scatter.png", "confidence.png"):
        assert (quick / name).stat().st_size > 10_000


def test_resume_keeps_finished_cases(quick, tmp_path):
    out = tmp_path / "again"
    shutil.copytree(quick, out)
    first = (out / "records.jsonl").read_text()
    assert main(["--quick", "--out", str(out), "--no-timing", "--no-figures", "--resume"]) == 0
    assert (out / "records.jsonl").read_text() == first  # nothing re-run, nothing lost
    data = json.loads((out / "bench.json").read_text())
    assert data["config"]["cases"] == 4 and len(data["records"]) == 12


def test_quick_legacy_benchmark(tmp_path):
    assert main(["--legacy", "--quick", "--kinds", "rocky", "--no-timing", "--no-figures",
                 "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "bench.json").read_text())
    assert data["config"]["mode"] == "legacy" and data["config"]["cases"] == 2
    assert data["summary"]["nominal"]["census"]["max_m"] < 1.0
    sizes = data["map_sizes"]
    assert sizes["0.5m"]["package_bytes"] < sizes["0.25m"]["package_bytes"]
    assert 0.9 < sizes["0.25m"]["kept_fraction"] < 1.0  # the route mask removed part of the map


def test_summary_counts():
    recs = [{"error_m": e, "ambiguous": a, "uncertainty_m": 0.5, "elapsed_s": 0.01}
            for e, a in [(0.1, False), (1.5, True), (2.5, False), (0.3, False)]]
    s = summarise(recs)
    assert (s["over_1m"], s["over_2m"], s["wrong_flagged"], s["wrong_unflagged"]) == (2, 1, 1, 1)
    assert s["uncertainty_coverage"] == 0.5


def test_targets():
    recs = [{"error_m": e, "ambiguous": a, "uncertainty_m": u, "quality": q, "truth_inside": i}
            for e, a, u, q, i in [(0.1, False, 0.3, 0.5, True), (0.2, False, 0.3, 0.6, True),
                                  (30.0, True, 40.0, 0.05, False), (1.5, True, 2.0, 0.13, True)]]
    t = targets(recs, 0.15)
    assert t["inside_within_1m_fraction"] == 2 / 3 and t["wrong_unflagged"] == 0
    assert t["max_quality_of_wrong"] == 0.13 and not t["met"]["quality_margin"]
    assert t["uncertainty_coverage_unflagged"] == 1.0 and t["met"]["uncertainty_le_3x_error_median"]


def test_stereo_pipeline_dispatch(monkeypatch):
    import sys
    import types
    seen = {}
    fake = types.ModuleType("Localizer.stereo.bench")
    fake.main = lambda argv: seen.setdefault("argv", argv) and 0
    monkeypatch.setitem(sys.modules, "Localizer.stereo.bench", fake)
    import Localizer.stereo
    monkeypatch.setattr(Localizer.stereo, "bench", fake, raising=False)
    assert main(["--pipeline", "stereo", "--quick"]) == 0
    assert seen["argv"] == ["--quick"]
