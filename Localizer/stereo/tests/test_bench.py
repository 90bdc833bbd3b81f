import json

from Localizer.bench import main as bench_main


def test_quick_stereo_benchmark_runs_and_reports(tmp_path):
    out = tmp_path / "b"
    assert bench_main(["--pipeline", "stereo", "--quick", "--kinds", "rocky", "--out", str(out)]) == 0
    res = json.loads((out / "bench.json").read_text())
    assert res["config"]["panoramas"] == 2
    nominal = res["summary"]["nominal"]["census"]
    assert nominal["n"] == 1 and nominal["mean_m"] < 1.0
    assert "mi" in res["summary"]["hard"]
    band = res["bands"]["nominal"]["1.5-5"]
    assert 0.0 < band["coverage_mean"] <= 1.0 and band["height_median_abs_m"] < 0.3
    for k in ("render_median_s", "sgbm_median_s", "grid_median_s", "pipeline_excl_render_median_s"):
        assert res["stages"][k] > 0
    assert res["onboard_timing"]["max_peak_memory_mb"] > 0
    for f in ("error_cdf.png", "coverage_height_by_band.png", "stage_times.png", "example_orthomosaic.png"):
        assert (out / f).stat().st_size > 1000
