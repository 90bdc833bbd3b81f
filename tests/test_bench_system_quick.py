"""The system benchmark's quick mode runs both ways of crossing idle time and reports its
figures and the issue-11 targets (speed is not asserted: figures go to BENCHMARKS.md)."""
import json

import pytest

from Ground.bench_system import main, stretched_plan_text


def test_quick_system_benchmark_reports_and_saves(tmp_path):
    assert main(["--quick", "--cycles", "skip", "--out", str(tmp_path)]) == 0
    results = json.loads((tmp_path / "system-quick-skip.json").read_text())
    assert [p["plan_hours"] for p in results["stretched_plans"]] == [1, 6]
    assert all(p["ok"] and p["events"] > 0 for p in results["stretched_plans"])
    assert results["idle_system"][0]["virtual_s"] == 600
    assert all(u["byte_identical"] for u in results["uart_transfer"])
    assert set(results["targets"]) == {"idle_per_wall"}   # the others need the full run


def test_stretched_plan_keeps_the_commands_and_stretches_the_waits():
    short, long = stretched_plan_text(1), stretched_plan_text(72)
    strip = lambda text: [line.split(" ", 1)[1] for line in text.splitlines()[1:] if line]
    assert strip(short) == strip(long) and len(strip(short)) == 5
    assert "R18:00:00" in long and "R00:15:00" in short


def test_a_single_transfer_for_instruction_counts(capsys):
    assert main(["--transfer", "16", "--rate", "40000"]) == 0
    figures = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert figures["bytes"] == 16 << 10 and figures["byte_identical"]


def test_a_single_transfer_refuses_a_bad_size(capsys):
    with pytest.raises(SystemExit):
        main(["--transfer", "0"])
    assert "--transfer and --rate must be positive" in capsys.readouterr().err
