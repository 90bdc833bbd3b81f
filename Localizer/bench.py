"""Benchmark of the localizer; the realistic benchmark is the default and the one the figures report.

    python -m Localizer.bench [--quick] [--split evaluation|calibration] [--per-kind 53] [--jobs 2]
                              [--scheduler ADDRESS] [--resume] [--out DIR]
    python -m Localizer.bench --summarise [--out DIR]                  the tables of the records already run
    python -m Localizer.bench --legacy [--quick] [--per-kind 66] ...   the original benchmark (regression check)
    python -m Localizer.bench --pipeline stereo ...                    the stereo pipeline's benchmark

Realistic cases (``Localizer.synthetic.realistic``: a correlated, artefacted and holed DTM with a
registration error, an orbital image with its own photometric function, surface change, attitude and
calibration errors, a rover DEM as noisy as the stereo pipeline's, low-texture and repetitive terrain, priors
up to 0.95 R and 15 % of the cases with the truth outside the disc) in two sun sets (nominal: azimuth
change <= 30 deg; hard: up to 180 deg) and two disjoint splits: ``calibration`` (what the matcher's
constants were fitted on) and ``evaluation`` (what is reported). Census, NCC and the DEM-only match run on
every case; the issue-17 targets are checked on census. Then the timing of each method in a fresh
single-threaded process, and figures. Each case's records are appended to ``records.jsonl`` as they finish
(``--resume`` skips the ones already there); ``bench.json`` holds the summary.

``--quick`` (the tests' mode) runs four realistic evaluation cases (rocky and ripples in the nominal set,
plains and a truth-outside-the-disc dunes case in the hard set) at a 15 m search radius with census, NCC and
DEM, times census, NCC and DEM (3 repeats) in a fresh process and draws the figures: it checks that
everything runs and writes its outputs, not the accuracy. ``--legacy --quick`` runs one case per terrain kind
and sun set, also at 15 m, without the DEM-weight sweep, and sizes the packages of a 100 m x 200 m map.
"""
from __future__ import annotations

import json
import math
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any, Sequence

from .benchlegacy import METHODS, SETS  # noqa: F401  (the stereo benchmark imports them from here)
from .benchstats import by_kind_table, markdown_table, summarise, targets, targets_table  # noqa: F401

REALISTIC_METHODS = ("census", "ncc", "dem")
QUICK_CASES = (("nominal", "rocky", 0), ("nominal", "ripples", 1), ("hard", "plains", 2), ("hard", "dunes", 3))
DEFAULT_PER_KIND = 53  # x 5 kinds = 265 cases per sun set
# The quick modes' cases (realistic and legacy) search 15 m: the world a case is generated on grows with the
# radius, and a quick mode checks that everything runs, not the accuracy at 30 m.
QUICK_RADIUS_M = 15.0


def _single_thread() -> None:
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"


def _finite_or_none(x: float) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


def run_realistic_case(split: str, sun_set: str, kind: str, index: int, radius: float,
                       methods: tuple[str, ...], cache_dir: str | None = None,
                       options: dict | None = None) -> list[dict[str, Any]]:
    """Every method on one realistic case; one record per method. ``options`` go to census's match."""
    _single_thread()
    from . import match
    from .synthetic.realistic import cached_case
    t0 = time.perf_counter()
    case = cached_case(kind, index, split=split, sun_set=sun_set, search_radius_m=radius, cache_dir=cache_dir)
    gen_s = time.perf_counter() - t0
    out = []
    for method in methods:
        opts = (options or {}) if method == "census" else {}
        r = match(case.orbital, case.ortho, prior=case.prior, search_radius_m=radius, method=method, **opts)
        de, dn = r.easting - case.truth[0], r.northing - case.truth[1]
        out.append({
            "split": split, "set": sun_set, "kind": kind, "index": index, "method": method,
            "truth_inside": case.truth_inside, "prior_distance_fraction": case.params["prior_distance_fraction"],
            "error_m": math.hypot(de, dn), "error_east_m": de, "error_north_m": dn,
            "ambiguous": bool(r.ambiguous), "quality": r.quality, "uncertainty_m": r.uncertainty_m,
            "peak_width_m": r.peak_width_m, "best_score": r.best_score, "second_score": r.second_score,
            "weights": r.weights, "relit": r.relit, "depth_z": _finite_or_none(r.depth_z),
            "dem_contrast": _finite_or_none(r.dem_contrast), "elapsed_s": r.elapsed_s, "generate_s": gen_s,
            "sun_azimuth_difference_deg": case.sun_azimuth_difference_deg,
            "rover_sun_elevation_deg": case.rover_sun[1],
            "ortho_valid_fraction": float(case.ortho.appearance_valid.mean()),
            "params": case.params})
    return out


def case_list(split: str, per_kind: int, kinds: tuple[str, ...]) -> list[tuple[str, str, str, int]]:
    return [(split, s, kind, i) for s in SETS for kind in kinds for i in range(per_kind)]


def _key(rec: dict[str, Any]) -> tuple[str, str, str, int]:
    return (rec["split"], rec["set"], rec["kind"], int(rec["index"]))


def run_cases(cases: list[tuple[str, str, str, int]], radius: float, methods: tuple[str, ...], jobs: int,
              scheduler: str | None, sink: Any, cache_dir: str | None = None, options: dict | None = None,
              task: Any = None) -> None:
    """Run the cases serially, or as Dask tasks (a LocalCluster on loopback, or ``scheduler``); ``sink``
    gets each case's records as they finish. ``task`` (``run_realistic_case``) runs one case."""
    task = task or run_realistic_case
    if jobs <= 1 and scheduler is None:
        for c in cases:
            sink(task(*c, radius, methods, cache_dir, options))
        return
    import logging

    from dask.distributed import Client, LocalCluster, as_completed
    _single_thread()  # workers inherit the environment
    logging.getLogger("distributed").setLevel(logging.ERROR)
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None, silence_logs=logging.ERROR)
    try:
        with Client(cluster if cluster is not None else scheduler) as client:
            futures = [client.submit(task, *c, radius, methods, cache_dir, options, pure=False)
                       for c in cases]
            for fut in as_completed(futures):
                sink(fut.result())
    finally:
        if cluster is not None:
            cluster.close()


def summarise_realistic(records: list[dict[str, Any]], ambiguity_threshold: float) -> dict[str, Any]:
    methods = list(dict.fromkeys(r["method"] for r in records))
    sets = list(dict.fromkeys(r["set"] for r in records))
    kinds = list(dict.fromkeys(r["kind"] for r in records))

    def sel(**kw):
        return [r for r in records if all(r[k] == v for k, v in kw.items())]
    summary = {s: {m: summarise(sel(set=s, method=m)) for m in methods} for s in sets}
    inside = {s: {m: summarise([r for r in sel(set=s, method=m) if r["truth_inside"]]) for m in methods}
              for s in sets}
    by_kind = {s: {k: summarise(sel(set=s, method="census", kind=k)) for k in kinds if sel(set=s, kind=k)}
               for s in sets} if "census" in methods else {}
    by_kind_inside = {s: {k: summarise([r for r in sel(set=s, method="census", kind=k) if r["truth_inside"]])
                          for k in kinds if sel(set=s, kind=k, truth_inside=True)}
                      for s in sets} if "census" in methods else {}
    tg = {}
    if "census" in methods:
        tg = {"all": targets(sel(method="census"), ambiguity_threshold)}
        tg.update({s: targets(sel(method="census", set=s), ambiguity_threshold) for s in sets})
    return {"summary": summary, "summary_truth_inside": inside, "by_kind_census": by_kind,
            "by_kind_census_truth_inside": by_kind_inside, "targets": tg}


def _load_records(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    out = []
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            pass  # a line cut by an interrupted run
    return out


def run_realistic(args: Any) -> int:
    from .cli import write_json_atomic
    from .confidence import ConfidenceModel
    from .synthetic.terrain import KINDS
    if args.quick:
        cases = [("evaluation", s, k, i) for s, k, i in QUICK_CASES]
    elif args.summarise:
        # the cases already in records.jsonl (e.g. of a run that was stopped): summarised, none run
        split = args.split
        cases = sorted({_key(r) for r in _load_records(args.out / "records.jsonl") if r["split"] == split},
                       key=lambda c: (list(SETS).index(c[1]), c[2], c[3]))
    else:
        kinds = tuple(args.kinds.split(",")) if args.kinds else KINDS
        cases = case_list(args.split, args.per_kind or DEFAULT_PER_KIND, kinds)
    methods = tuple(args.methods.split(",")) if args.methods else REALISTIC_METHODS
    args.out.mkdir(parents=True, exist_ok=True)
    jsonl = args.out / "records.jsonl"
    records = [r for r in _load_records(jsonl) if r["method"] in methods] if args.resume or args.summarise else []
    done = {_key(r) for r in records}
    todo = [c for c in cases if c not in done]
    wanted = set(cases)
    records = [r for r in records if _key(r) in wanted]
    print(f"{len(cases)} realistic cases ({len(cases) - len(todo)} already done), methods {', '.join(methods)}, "
          f"{args.jobs} job(s)", flush=True)
    t0 = time.perf_counter()
    with open(jsonl, "a" if args.resume or args.summarise else "w") as f:
        def sink(recs: list[dict[str, Any]]) -> None:
            records.extend(recs)
            for r in recs:
                f.write(json.dumps(r) + "\n")
            f.flush()
            c = next(r for r in recs if r["method"] == methods[0])
            n = len({_key(r) for r in records})
            print(f"[{n}/{len(cases)}] {c['set']:7s} {c['kind']:7s} #{c['index']:<3d} "
                  f"{'inside ' if c['truth_inside'] else 'OUTSIDE'} {methods[0]} {c['error_m']:7.2f} m "
                  f"q {c['quality']:.3f}{' flagged' if c['ambiguous'] else ''}  {time.perf_counter() - t0:.0f} s",
                  flush=True)
        run_cases(todo, args.radius, methods, args.jobs, args.scheduler, sink, args.cache, None)
    cases_s = time.perf_counter() - t0
    threshold = ConfidenceModel().ambiguity_threshold
    result: dict[str, Any] = {
        "config": {"mode": "realistic", "quick": args.quick, "split": "evaluation" if args.quick else args.split,
                   "cases": len(cases), "methods": list(methods), "search_radius_m": args.radius,
                   "jobs": args.jobs, "machine": platform.machine(), "cpus": os.cpu_count(),
                   "cases_wall_s": cases_s, "load_average_end": os.getloadavg(),
                   "ambiguity_threshold": threshold},
        **summarise_realistic(records, threshold)}
    print(markdown_table(result["summary"]))
    print("\nCensus by terrain (truth inside the disc):\n" + by_kind_table(result["by_kind_census_truth_inside"]))
    print("\nTargets (issue 17; census):\n" + targets_table(result["targets"]))
    for name, t in result["targets"].items():
        print(f"targets ({name}):", json.dumps(t))
    if not args.no_timing:
        from .benchtiming import fresh_timing
        result["timing"] = fresh_timing(args.quick)
        print("timing (fresh single-threaded process):", json.dumps(result["timing"]), flush=True)
    result["records"] = records
    write_json_atomic(args.out / "bench.json", result, make_parents=True)
    if not args.no_figures:
        from . import benchplots
        benchplots.realistic_figures(records, args.out)
    print(f"wrote {args.out / 'bench.json'}")
    return 0


def _parser():
    from .cliutil import CliParser
    p = CliParser(prog="python -m Localizer.bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--pipeline", choices=("core", "stereo"), default="core")
    p.add_argument("--legacy", action="store_true", help="the original benchmark (regression check)")
    p.add_argument("--quick", action="store_true", help="a few cases and repeats (the tests' mode)")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (bench-results/localizer, or .../localizer-legacy)")
    p.add_argument("--jobs", type=int, default=1, help="worker processes (Dask LocalCluster when > 1)")
    p.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler")
    p.add_argument("--resume", action="store_true", help="keep the records already in OUT/records.jsonl")
    p.add_argument("--summarise", action="store_true",
                   help="run nothing: summarise the records already in OUT/records.jsonl (of --split)")
    p.add_argument("--split", choices=("evaluation", "calibration"), default="evaluation")
    p.add_argument("--per-kind", type=int, default=None,
                   help=f"cases per terrain kind and sun set ({DEFAULT_PER_KIND}; legacy 66)")
    p.add_argument("--kinds", default=None, help="terrain kinds, comma-separated (all)")
    p.add_argument("--methods", default=None, help=f"methods ({','.join(REALISTIC_METHODS)}; mi is slow)")
    p.add_argument("--radius", type=float, default=None,
                   help=f"search radius, m (30; --quick: {QUICK_RADIUS_M:g}, a smaller world to generate)")
    p.add_argument("--seed-base", type=int, default=None, help="legacy only: seeds are base*(set+1)+i (1000)")
    p.add_argument("--cache", default=None, help="folder to keep generated cases in (and reuse them from)")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--no-timing", action="store_true", help="skip the fresh-process timing")
    p.add_argument("--timing-only", action="store_true", help="only the timing and memory (timing.json)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    from .cliutil import run_cli
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--pipeline" in argv and argv[argv.index("--pipeline") + 1:argv.index("--pipeline") + 2] == ["stereo"]:
        i = argv.index("--pipeline")
        rest = argv[:i] + argv[i + 2:]
        from .stereo import bench as stereo_bench  # imported lazily: it pulls in OpenCV and the renderer
        return run_cli(lambda: stereo_bench.main(rest))

    def body() -> int:
        args = _parser().parse_args(argv)
        if args.jobs < 1 or (args.per_kind is not None and args.per_kind < 1):
            from .errors import InputError
            raise InputError("--jobs and --per-kind must be at least 1")
        if args.timing_only:
            from .benchtiming import fresh_timing
            from .cli import write_json_atomic
            out = args.out or Path("bench-results/localizer")
            t = fresh_timing(args.quick)
            print("timing (fresh single-threaded process):", json.dumps(t))
            write_json_atomic(out / "timing.json", t, make_parents=True)
            return 0
        if args.radius is not None and not (0.0 < args.radius <= 100.0):
            from .errors import InputError
            raise InputError(f"--radius must be in (0, 100] m, got {args.radius:g}")
        if args.radius is None:
            args.radius = QUICK_RADIUS_M if args.quick else 30.0
        if args.legacy:
            from . import benchlegacy
            args.out = args.out or Path("bench-results/localizer-legacy")
            return benchlegacy.run(args)
        args.out = args.out or Path("bench-results/localizer")
        return run_realistic(args)

    return run_cli(body)


if __name__ == "__main__":
    sys.exit(main())
