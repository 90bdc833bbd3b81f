"""The benchmark's quick mode runs end to end and writes its JSON and figures."""

import json

from Localizer.bench import main, summarise


def test_quick_benchmark(tmp_path):
    assert main(["--quick", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "bench.json").read_text())
    assert data["config"]["cases"] == 8
    for s in ("nominal", "hard"):
        for m in ("census", "ncc", "mi", "dem"):
            row = data["summary"][s][m]
            assert row["n"] == 4
            assert {"mean_m", "median_m", "p99_m", "max_m", "over_1m", "over_2m", "wrong_flagged",
                    "uncertainty_coverage", "runtime_median_s"} <= set(row)
    assert data["summary"]["nominal"]["census"]["max_m"] < 1.0
    assert data["timing"]["census_30m_median_s"] > 0
    assert data["map_sizes"]["0.5m"]["package_bytes"] < data["map_sizes"]["0.25m"]["package_bytes"]
    for name in ("fig6_error_histogram.png", "fig7_error_scatter.png", "fig8_score_surfaces.png"):
        assert (tmp_path / name).stat().st_size > 10_000


def test_summary_counts():
    recs = [{"error_m": e, "ambiguous": a, "uncertainty_m": 0.5, "elapsed_s": 0.01}
            for e, a in [(0.1, False), (1.5, True), (2.5, False), (0.3, False)]]
    s = summarise(recs)
    assert (s["over_1m"], s["over_2m"], s["wrong_flagged"], s["wrong_unflagged"]) == (2, 1, 1, 1)
    assert s["uncertainty_coverage"] == 0.5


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
