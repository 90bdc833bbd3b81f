"""Fits a decision constant on the realistic benchmark's calibration split, never on what is reported.

    python -m Localizer.benchcalib [--per-kind 30] [--sets nominal,hard] [--jobs 2] [--out DIR] [--cache DIR]
                                   [--resume]
    python -m Localizer.benchcalib --quick ...        two rocky cases at 15 m (the tests' mode)

For each calibration case the census cost surfaces are computed once (``matcher.prepare``) and every
candidate value of ``DEM_LIFT_CONTRAST_MIN`` is tried on them (``matcher.decide``). The rule, fixed before
the run: the smallest candidate with which no answer more than 1 m off scores a quality above 80 % of the
ambiguity threshold (issue 17's safety margin), so that as many right answers as possible keep the quality
the DEM term gives them; if none does, the largest. Each case's records go to ``OUT/calibration.jsonl`` as
they finish (``--resume`` keeps them), the per-candidate table to ``OUT/calibration.json``.
"""
from __future__ import annotations

import dataclasses
import json
import math
import sys
from pathlib import Path
from typing import Any, Sequence

from .bench import _finite_or_none, _key, _load_records, _single_thread, case_list, run_cases
from .stereo.io import write_json_atomic
from .synthetic.terrain import KINDS

CANDIDATES = (0.50, 0.55, 0.60, 0.65)
WRONG_M = 1.0
MARGIN = 0.8  # of the ambiguity threshold


def calibrate_case(split: str, sun_set: str, kind: str, index: int, radius: float,
                   candidates: tuple[float, ...], cache_dir: str | None = None,
                   options: dict | None = None) -> list[dict[str, Any]]:
    """One record per candidate: the decision on one case's surfaces with that candidate."""
    _single_thread()
    from . import matcher
    from .synthetic.realistic import cached_case
    case = cached_case(kind, index, split=split, sun_set=sun_set, search_radius_m=radius, cache_dir=cache_dir)
    surfaces, params = matcher.prepare(case.orbital, case.ortho, prior=case.prior, search_radius_m=radius,
                                       method="census", **(options or {}))
    out = []
    for value in candidates:
        r = matcher.decide(surfaces, dataclasses.replace(params, dem_lift_contrast_min=value))
        out.append({"split": split, "set": sun_set, "kind": kind, "index": index, "candidate": value,
                    "truth_inside": case.truth_inside,
                    "error_m": math.hypot(r.easting - case.truth[0], r.northing - case.truth[1]),
                    "quality": r.quality, "ambiguous": bool(r.ambiguous), "uncertainty_m": r.uncertainty_m,
                    "dem_contrast": _finite_or_none(r.dem_contrast),
                    "sun_azimuth_difference_deg": case.sun_azimuth_difference_deg})
    return out


def candidate_table(records: list[dict[str, Any]], threshold: float) -> list[dict[str, Any]]:
    rows = []
    for value in sorted({r["candidate"] for r in records}):
        mine = [r for r in records if r["candidate"] == value]
        wrong = [r for r in mine if r["error_m"] > WRONG_M]
        unflagged = [r for r in mine if not r["ambiguous"]]
        rows.append({
            "candidate": value, "cases": len(mine),
            "wrong": len(wrong), "wrong_unflagged": sum(not r["ambiguous"] for r in wrong),
            "highest_wrong_quality": max((r["quality"] for r in wrong), default=0.0),
            "right_unflagged": sum(r["error_m"] <= WRONG_M for r in unflagged),
            "coverage_unflagged": (sum(r["error_m"] <= r["uncertainty_m"] for r in unflagged) / len(unflagged)
                                   if unflagged else None),
            "margin_met": max((r["quality"] for r in wrong), default=0.0) <= MARGIN * threshold})
    return rows


def choose(rows: list[dict[str, Any]]) -> float:
    met = [row["candidate"] for row in rows if row["margin_met"]]
    return min(met) if met else max(row["candidate"] for row in rows)


def main(argv: Sequence[str] | None = None) -> int:
    from .cliutil import CliParser, run_cli
    from .matcher import DEFAULT_CONFIDENCE
    p = CliParser(prog="python -m Localizer.benchcalib", description=__doc__.split("\n\n")[0])
    p.add_argument("--per-kind", type=int, default=30, help="calibration cases per terrain kind and sun set")
    p.add_argument("--jobs", type=int, default=1, help="worker processes (Dask LocalCluster when > 1)")
    p.add_argument("--radius", type=float, default=30.0, help="search radius, m")
    p.add_argument("--out", type=Path, default=Path("bench-results/localizer-calibration"))
    p.add_argument("--cache", default=None, help="folder to keep generated cases in (and reuse them from)")
    p.add_argument("--resume", action="store_true", help="keep the records already in OUT/calibration.jsonl")
    p.add_argument("--sets", default="nominal,hard", help="sun sets, comma-separated (nominal,hard)")
    p.add_argument("--quick", action="store_true", help="one rocky case per sun set at 15 m (checks it runs)")

    def body() -> int:
        args = p.parse_args(argv)
        if args.per_kind < 1 or args.jobs < 1:
            p.error("--per-kind and --jobs must be at least 1")
        args.out.mkdir(parents=True, exist_ok=True)
        log = args.out / "calibration.jsonl"
        records = _load_records(log) if args.resume and log.exists() else []
        if not args.resume:
            log.write_text("")
        done = {_key(r) for r in records}
        kinds, per_kind, radius = (("rocky",), 1, 15.0) if args.quick else (KINDS, args.per_kind, args.radius)
        sets = args.sets.split(",")
        if not set(sets) <= {"nominal", "hard"}:
            p.error(f"--sets: nominal and/or hard, got {args.sets!r}")
        cases = [c for c in case_list("calibration", per_kind, kinds) if c not in done and c[1] in sets]

        def sink(recs: list[dict[str, Any]]) -> None:
            records.extend(recs)
            with open(log, "a") as f:
                f.writelines(json.dumps(r) + "\n" for r in recs)

        run_cases(cases, radius, CANDIDATES, args.jobs, None, sink, args.cache, task=calibrate_case)
        rows = candidate_table(records, DEFAULT_CONFIDENCE.ambiguity_threshold)
        chosen = choose(rows)
        for row in rows:
            print(json.dumps(row))
        print(f"chosen DEM_LIFT_CONTRAST_MIN: {chosen}")
        write_json_atomic(args.out / "calibration.json", {"rows": rows, "chosen": chosen, "per_kind": per_kind,
                                                          "kinds": list(kinds), "radius_m": radius})
        return 0

    return run_cli(body)


if __name__ == "__main__":
    sys.exit(main())
