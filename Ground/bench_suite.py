"""The test suite's own benchmark (issue 13): the README's test command, run several times in a row,
optionally with a CPU-bound process busy beside it, and each run's wall time, CPU and outcome.

    python -m Ground.bench_suite [--runs N] [--hog] [--out DIR] [-- PYTEST-ARGS ...]

`--hog` starts one CPU-bound process (a busy loop at normal priority) for the whole benchmark, as
the issue's target asks ("passes with the machine's other core busy"). Each run is
`python -m pytest -q` in the project's folder (pyproject's options apply: the parallel workers);
arguments after `--` replace its paths and options (`--quick` runs one small test file, to check
the benchmark itself). The figures are printed and saved as `bench-results/suite.json`, each run's
whole output as `bench-results/suite-run<N>.log`.
"""
from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

from Ground.bench_results import save

ROOT = Path(__file__).resolve().parent.parent
QUICK = ["-n", "0", "Fw/test/test_ticks.py"]   # one small file in one process
TARGET_WALL_S = 300.0          # the "under 5 minutes"
HOG = "while True:\n    pass\n"


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_once(pytest_args: list[str], log: Path) -> dict:
    """One run of the test command; its whole output goes to ``log`` (what a failure says)."""
    cpu0, start = _children_cpu(), time.perf_counter()
    result = subprocess.run([sys.executable, "-m", "pytest", "-q", *pytest_args], cwd=ROOT,
                            capture_output=True, text=True)
    wall = time.perf_counter() - start
    log.parent.mkdir(parents=True, exist_ok=True)
    log.write_text(result.stdout + result.stderr)
    lines = result.stdout.splitlines()
    summary = next((line for line in reversed(lines)
                    if re.search(r"\d+ (passed|failed|error)", line)), "")
    # pytest's short summary: what failed, and why, in a line each.
    failures = [line for line in lines if line.startswith(("FAILED ", "ERROR "))]
    return {"wall_s": round(wall, 1), "cpu_s": round(_children_cpu() - cpu0, 1),
            "exit_code": result.returncode, "passed": result.returncode == 0,
            "summary": summary.strip("= "), "failures": failures, "log": str(log),
            "load_average_after": os.getloadavg()}


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    own = argv[:argv.index("--")] if "--" in argv else argv
    parser = argparse.ArgumentParser(prog="python -m Ground.bench_suite", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=3, help="runs in a row (default 3)")
    parser.add_argument("--hog", action="store_true", help="a CPU-bound process busy beside the runs")
    parser.add_argument("--quick", action="store_true", help=f"run only {' '.join(QUICK)}")
    parser.add_argument("--out", type=Path, default=ROOT / "bench-results")
    args = parser.parse_args(own)
    if args.runs < 1:
        parser.error("--runs must be at least 1")
    pytest_args = extra or (QUICK if args.quick else [])
    hog = subprocess.Popen([sys.executable, "-c", HOG]) if args.hog else None
    runs = []
    try:
        for i in range(args.runs):
            run = run_once(pytest_args, args.out / f"suite-run{i + 1}.log")
            runs.append(run)
            print(f"run {i + 1}: {run['wall_s']:.1f} s wall, {run['cpu_s']:.1f} s CPU, "
                  f"{'passed' if run['passed'] else 'FAILED'} ({run['summary']})", flush=True)
            for line in run["failures"]:
                print("  " + line[:300], flush=True)
    finally:
        if hog is not None:
            hog.kill()
            hog.wait()
    results = {"pytest_args": pytest_args, "hog": args.hog, "cpus": os.cpu_count(), "runs": runs,
               "all_passed": all(r["passed"] for r in runs),
               "max_wall_s": max(r["wall_s"] for r in runs)}
    if not pytest_args:
        results["target"] = {"wall_s_max": TARGET_WALL_S,
                             "met": results["all_passed"] and results["max_wall_s"] < TARGET_WALL_S}
    path = save(results, args.out, "suite.json" if not pytest_args else "suite-subset.json")
    print(f"max {results['max_wall_s']:.1f} s wall; all passed: {results['all_passed']}; saved {path}")
    return 0 if results["all_passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
