"""The suite benchmark's quick mode: runs in a row beside a CPU hog, each with its wall time, CPU
and outcome, saved as JSON; a failing run is reported as failed (speed is not asserted)."""
import json

from Ground.bench_suite import main


def test_quick_suite_benchmark_runs_beside_a_hog_and_saves(tmp_path, capsys):
    # One run: the hog burns a core for as long as the benchmark lasts.
    assert main(["--quick", "--runs", "1", "--hog", "--out", str(tmp_path)]) == 0
    results = json.loads((tmp_path / "suite-subset.json").read_text())
    assert results["hog"] and len(results["runs"]) == 1 and results["all_passed"]
    run = results["runs"][0]
    assert run["cpu_s"] > 0 and " passed" in run["summary"] and run["failures"] == []
    assert set(run) >= {"wall_s", "exit_code", "load_average_after"}
    assert "target" not in results          # the target is the whole suite's
    assert capsys.readouterr().out.count(" s wall, ") == 1


def test_a_failing_run_is_reported(tmp_path, capsys):
    assert main(["--runs", "1", "--out", str(tmp_path), "--", "-n", "0", "no/such/tests"]) == 1
    run = json.loads((tmp_path / "suite-subset.json").read_text())["runs"][0]
    assert not run["passed"] and run["exit_code"] != 0 and run["failures"] == []   # nothing ran
    assert "no/such/tests" in (tmp_path / "suite-run1.log").read_text()    # what it said is kept
    assert "FAILED" in capsys.readouterr().out
