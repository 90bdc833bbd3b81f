"""The framework benchmark's quick mode runs and reports sane figures (speed is not asserted:
figures are recorded in BENCHMARKS.md, not tested)."""
import json

from Ground.bench import main


def test_quick_benchmark_reports_and_saves(tmp_path):
    assert main(["--quick", "--out", str(tmp_path)]) == 0
    results = json.loads((tmp_path / "framework-quick.json").read_text())
    assert results["simulation"]["virtual_per_wall"] > 0
    assert results["simulation"]["downlink_bytes"] > 0   # telemetry and events were framed
    assert results["dispatch"]["commands"] == 2000
    rt = results["gds_round_trip"]
    assert 0 < rt["median_ms"] <= rt["p95_ms"] <= rt["max_ms"]
