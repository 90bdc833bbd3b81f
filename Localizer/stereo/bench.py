"""Full-pipeline benchmark: rendered NavCam panoramas -> stereo orthomosaic -> match.

    python -m Localizer.bench --pipeline stereo [--quick] [--per-kind N] [--jobs N] [--out DIR]

Each case is a core synthetic case (``Localizer.synthetic.make_case``: world, orbital map, truth, prior, map
and rover suns; nominal set = sun azimuth change <= 30 deg, hard set <= 180 deg) whose rover orthomosaic is
replaced by the real thing: a NavCam panorama rendered at the true position (3-5 wedges, random heading)
and run through ``orthomosaic_from_panorama``. Census runs on every case, NCC on every case, MI on the
hard set. Reported: the core benchmark's statistics, orthomosaic coverage and height error by range band,
per-stage times; then single-core timing and peak memory of the onboard program itself (a fresh process
per run, ``cv2.setNumThreads(1)`` and one BLAS thread). JSON and PNG figures go to ``--out``
(default bench-results/stereo, gitignored).
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any, Sequence

import numpy as np

BANDS = [(1.5, 5.0), (5.0, 10.0), (10.0, 15.0), (15.0, 20.0)]
STAGES = ("render", "radiometry", "rectify", "sgbm", "reproject", "grid", "match_census")


def _single_thread() -> None:
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"


def _wedges_for(rng: np.random.Generator) -> list[tuple[float, float]]:
    """Five wedges most of the time, sometimes four or three (covering 360 degrees less completely)."""
    from ..render import default_wedges
    n = int(rng.choice([5, 5, 5, 5, 5, 5, 4, 4, 3, 3]))
    start = float(rng.uniform(0.0, 360.0))
    if n == 5:
        return default_wedges(5, -25.0, start)
    return [((start + i * 72.0) % 360.0, -25.0) for i in range(n)]  # the same pointing, fewer wedges


def truth_heights(terrain, ground: np.ndarray, size: int, res_m: float) -> np.ndarray:
    """Mean true height of each orthomosaic DEM cell above the rover's ground point."""
    from ..render.terrain import sample
    from .gridding import cell_centres
    e, n = cell_centres(size, res_m)
    f = max(1, int(round(res_m / terrain.res_m)))
    sub = (np.arange(f) + 0.5) / f * res_m - res_m / 2
    acc = np.zeros_like(e)
    for dy in sub:
        for dx in sub:
            acc += sample(terrain.dem, *terrain.to_pixel(e + ground[0] + dx, n + ground[1] + dy))
    return acc / (f * f) - ground[2]


def band_stats(ortho, true_dem: np.ndarray) -> dict[str, Any]:
    from .gridding import cell_centres, ring_coverage
    cov = ring_coverage(ortho.appearance_valid, ortho.res_m, BANDS + [(1.5, 10.0), (1.5, 20.0)])
    e, n = cell_centres(ortho.dem.shape[0], ortho.dem_res_m)
    r = np.hypot(e, n)
    err = ortho.dem - true_dem
    h: dict[str, Any] = {}
    for lo, hi in BANDS + [(1.5, 10.0), (1.5, 20.0)]:
        sel = (r >= lo) & (r < hi) & np.isfinite(err)
        key = f"{lo:g}-{hi:g}"
        if sel.sum() == 0:
            h[key] = {"n": 0}
            continue
        x = err[sel]
        h[key] = {"n": int(sel.sum()), "median_abs_m": float(np.median(np.abs(x))),
                  "rms_m": float(np.sqrt(np.mean(x ** 2))), "p90_abs_m": float(np.percentile(np.abs(x), 90)),
                  "bias_m": float(np.median(x))}
    return {"coverage": cov, "height_error": h}


def with_knowledge_errors(pano, rng: np.random.Generator, *, heading_deg: float = 0.5, tilt_deg: float = 0.1,
                          focal_rel: float = 0.002, principal_px: float = 0.5, stereo_yaw_deg: float = 0.02,
                          baseline_rel: float = 0.001) -> tuple[Any, dict[str, float]]:
    """The panorama as the pipeline knows it: the attitude (SunFind: heading 0.5 deg, tilt 0.1 deg, 1 sigma)
    and the camera calibration (focal length 0.2 %, principal point 0.5 px, stereo yaw 0.02 deg, i.e. about
    0.1 px of disparity at 640 px, baseline 0.1 %) differ from the truth the images were rendered with."""
    import cv2

    from .geometry import Attitude
    from .panorama import Panorama

    def cam(c):
        f = 1.0 + rng.normal(0.0, focal_rel)
        return dataclasses.replace(c, fx=c.fx * f, fy=c.fy * f, cx=c.cx + rng.normal(0.0, principal_px),
                                   cy=c.cy + rng.normal(0.0, principal_px))
    rig = pano.rig
    yaw = np.radians(rng.normal(0.0, stereo_yaw_deg))
    r_err, _ = cv2.Rodrigues(np.array([0.0, yaw, 0.0]))
    new_rig = dataclasses.replace(rig, left=cam(rig.left), right=cam(rig.right), R=r_err @ rig.R,
                                  T=rig.T * (1.0 + rng.normal(0.0, baseline_rel)))
    a = pano.attitude
    d = {"heading_error_deg": float(rng.normal(0.0, heading_deg)), "pitch_error_deg": float(rng.normal(0.0, tilt_deg)),
         "roll_error_deg": float(rng.normal(0.0, tilt_deg)), "stereo_yaw_error_deg": float(np.degrees(yaw))}
    att = Attitude(a.heading_deg + d["heading_error_deg"], a.pitch_deg + d["pitch_error_deg"],
                   a.roll_deg + d["roll_error_deg"])
    return Panorama(new_rig, att, pano.wedges, pano.radiometry, dict(pano.meta)), d


def run_case(kind: str, seed: int, set_name: str, radius: float, width: int, hard_methods: tuple[str, ...],
             keep_example: bool = False, oversample: float = 1.25, realistic: bool = False,
             split: str = "evaluation", compare_original: bool = False) -> dict[str, Any]:
    """One panorama through the whole pipeline; a record per case (methods inside).

    ``realistic``: the case is ``Localizer.synthetic.realistic``'s (``seed`` is its index), the panorama is
    rendered on the surface as it is at the rover's visit, and the pipeline is given an attitude and a
    camera calibration with realistic errors (``with_knowledge_errors``)."""
    _single_thread()
    import cv2
    cv2.setNumThreads(1)
    from .. import match
    from ..bench import SETS
    from ..render import Scene, Sun, render_panorama
    from ..render.worlds import local_position, terrain_from_world
    from ..synthetic import make_case
    from .camera import navcam_rig
    from .pipeline import ORIGINAL_PIPELINE, PipelineOptions, orthomosaic_from_panorama

    knowledge: dict[str, float] = {}
    if realistic:
        from ..synthetic.realistic import make_realistic_case
        rc = make_realistic_case(kind, seed, split=split, sun_set=set_name, search_radius_m=radius)
        world, orbital, truth_en, prior, rover_sun = rc.rover_world, rc.orbital, rc.truth, rc.prior, rc.rover_sun
        inside, daz = rc.truth_inside, rc.sun_azimuth_difference_deg
        rng = np.random.default_rng(rc.params.get("entropy", [seed]) + [5151])
    else:
        case = make_case(kind, seed, max_sun_azimuth_diff_deg=SETS[set_name], search_radius_m=radius)
        world, orbital, truth_en, prior, rover_sun = case.world, case.orbital, case.truth, case.prior, case.rover_sun
        inside, daz = True, case.sun_azimuth_difference_deg
        rng = np.random.default_rng([seed, 5150, int(SETS[set_name])])
    wedges = _wedges_for(rng)
    heading = float(rng.uniform(0.0, 360.0))
    terrain = terrain_from_world(world)
    le, ln = local_position(world, *truth_en, orbital.latitude_true_scale_deg)
    t0 = time.perf_counter()
    pano, truth = render_panorama(Scene(terrain, Sun(*rover_sun)), navcam_rig(width, width * 3 // 4),
                                  le, ln, heading, wedges, seed=seed, oversample=oversample)
    stages = {"render": time.perf_counter() - t0}
    exact = pano
    if realistic:
        pano, knowledge = with_knowledge_errors(pano, rng)
    ortho = orthomosaic_from_panorama(pano, timings=stages, latitude_deg=world.latitude_deg, sun=rover_sun)
    ground = np.array(truth["rover_ground_enz"])
    heights = truth_heights(terrain, ground, ortho.dem.shape[0], ortho.dem_res_m)
    stats = band_stats(ortho, heights)
    if compare_original:
        # the same panorama, exact knowledge, through the current and the original pipeline options
        for label, popts in (("current_exact", PipelineOptions()), ("original_exact", ORIGINAL_PIPELINE)):
            stats[label] = band_stats(orthomosaic_from_panorama(exact, popts), heights)
    methods = ("census", "ncc") + (hard_methods if set_name == "hard" else ())
    results = {}
    example = None
    for m in methods:
        t0 = time.perf_counter()
        r = match(orbital, ortho, prior=prior, search_radius_m=radius, method=m)
        el = time.perf_counter() - t0
        stages[f"match_{m}"] = el
        de, dn = r.easting - truth_en[0], r.northing - truth_en[1]
        results[m] = {"error_m": math.hypot(de, dn), "error_east_m": de, "error_north_m": dn,
                      "ambiguous": bool(r.ambiguous), "quality": r.quality, "uncertainty_m": r.uncertainty_m,
                      "peak_width_m": r.peak_width_m, "elapsed_s": el}
        if m == "census" and keep_example:
            example = _example_arrays(orbital, ortho, (r.easting, r.northing))
    rec = {"set": set_name, "kind": kind, "seed": seed, "wedges": len(wedges), "heading_deg": heading,
           "sun_azimuth_difference_deg": daz, "rover_sun_elevation_deg": rover_sun[1], "truth_inside": inside,
           "realistic": realistic, "knowledge_errors": knowledge, "methods": results, "stages_s": stages, **stats}
    if example is not None:
        rec["_example"] = example
    return rec


def _example_arrays(orbital, ortho, found: tuple[float, float]) -> dict[str, Any]:
    """The orbital appearance around the found position, same extent as the orthomosaic (for the figure)."""
    h, w = ortho.appearance.shape
    res = orbital.appearance_res_m
    c = int(round((found[0] - orbital.origin[0]) / res))
    r = int(round((orbital.origin[1] - found[1]) / res))
    r0, c0 = r - h // 2, c - w // 2
    crop = np.full((h, w), np.nan)
    rs, cs = max(r0, 0), max(c0, 0)
    re, ce = min(r0 + h, orbital.appearance.shape[0]), min(c0 + w, orbital.appearance.shape[1])
    crop[rs - r0:re - r0, cs - c0:ce - c0] = orbital.appearance[rs:re, cs:ce]
    return {"ortho": ortho.appearance.tolist(), "map": crop.tolist(), "dem": ortho.dem.tolist()}


def summarise_records(records: list[dict[str, Any]], method: str) -> dict[str, Any]:
    from ..bench import summarise
    rows = [dict(r["methods"][method], set=r["set"]) for r in records if method in r["methods"]]
    return summarise(rows) if rows else {}


def band_summary(records: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if not records:
        return out
    for lo, hi in BANDS + [(1.5, 10.0), (1.5, 20.0)]:
        key = f"{lo:g}-{hi:g}"
        cov = [r["coverage"][key] for r in records]
        he = [r["height_error"][key] for r in records if r["height_error"][key]["n"] > 0]
        out[key] = {"coverage_mean": float(np.mean(cov)), "coverage_median": float(np.median(cov)),
                    "height_median_abs_m": float(np.median([x["median_abs_m"] for x in he])) if he else None,
                    "height_rms_m_median": float(np.median([x["rms_m"] for x in he])) if he else None,
                    "height_p90_abs_m_median": float(np.median([x["p90_abs_m"] for x in he])) if he else None,
                    "height_bias_m_median": float(np.median([x["bias_m"] for x in he])) if he else None}
    return out


def stage_summary(records: list[dict[str, Any]]) -> dict[str, float]:
    keys = sorted({k for r in records for k in r["stages_s"]})
    out = {f"{k}_median_s": float(np.median([r["stages_s"][k] for r in records if k in r["stages_s"]])) for k in keys}
    pipe = [sum(r["stages_s"][k] for k in ("radiometry", "rectify", "sgbm", "reproject", "grid")) for r in records]
    out["pipeline_excl_render_median_s"] = float(np.median(pipe))
    return out


def onboard_timing(width: int, repeats: int, workdir: Path, wedges: int = 5,
                   oversample: float = 1.25) -> dict[str, Any]:
    """Median single-core time and peak memory of ``python -m Localizer localize`` on ``wedges`` pairs (5; the
    quick mode's 2 check that it runs, not its time), fresh process per run (rendering excluded: the
    panorama is written first)."""
    from .. import onboard
    from ..mappackage import save_map_package
    from ..render import Scene, Sun, default_wedges, render_panorama
    from ..render.worlds import local_position, terrain_from_world
    from ..synthetic import make_case
    from .camera import navcam_rig
    case = make_case("rocky", 9001)
    save_map_package(workdir / "site.cmap", case.orbital)
    le, ln = local_position(case.world, *case.truth, case.orbital.latitude_true_scale_deg)
    pano, _ = render_panorama(Scene(terrain_from_world(case.world), Sun(*case.rover_sun)),
                              navcam_rig(width, width * 3 // 4), le, ln, 40.0, default_wedges(wedges), seed=9001,
                              oversample=oversample)
    pano.save(workdir / "pano")
    onboard.write_input(workdir / "input.json", map_file=workdir / "site.cmap",
                        panorama_file=workdir / "pano" / "panorama.json", prior=case.prior,
                        latitude_deg=case.world.latitude_deg, sun=case.rover_sun, options={"threads": 1})
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    repo = Path(__file__).resolve().parents[2]
    runs = []
    for i in range(repeats):
        out = workdir / f"result{i}.json"
        t0 = time.perf_counter()
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        p = subprocess.run([sys.executable, "-m", "Localizer", "localize", str(workdir / "input.json"),
                            "--output", str(out)], cwd=repo, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)  # this child's CPU, start-up included
        if p.returncode != 0:
            raise RuntimeError(f"onboard program failed: {p.stderr}")
        res = json.loads(out.read_text())
        runs.append({"wall_s": wall, "cpu_s": cpu, "peak_memory_mb": res["peak_memory_mb"], **res["timings_s"],
                     "error_m": math.hypot(res["position"]["easting"] - case.truth[0],
                                           res["position"]["northing"] - case.truth[1])})
    keys = runs[0].keys()
    return {"width": width, "wedges": wedges, "repeats": repeats, "median": {k: float(np.median([r[k] for r in runs])) for k in keys},
            "max_peak_memory_mb": float(max(r["peak_memory_mb"] for r in runs)), "load_average": os.getloadavg()}


def main(argv: Sequence[str] | None = None) -> int:
    from ..cliutil import CliParser
    p = CliParser(prog="python -m Localizer.bench --pipeline stereo",
                  description="Full stereo pipeline benchmark on rendered NavCam panoramas.")
    p.add_argument("--quick", action="store_true", help="a few small panoramas (for the tests)")
    p.add_argument("--legacy", action="store_true",
                   help="the original cases (exact attitude and calibration, the original orbital maps); "
                        "default: the realistic benchmark's cases with attitude and calibration errors")
    p.add_argument("--split", choices=("evaluation", "calibration"), default="evaluation")
    p.add_argument("--compare-original", action="store_true",
                   help="also grid each panorama with exact attitude and calibration through the current and "
                        "the original pipeline options (coverage and height error before/after)")
    p.add_argument("--per-kind", type=int, default=None, help="panoramas per terrain kind and set (33; quick 1)")
    p.add_argument("--width", type=int, default=None, help="image width, 4:3 (640; quick 320)")
    p.add_argument("--jobs", type=int, default=1, help="worker processes (stage times then share the cores)")
    p.add_argument("--radius", type=float, default=None,
                   help="search radius, m (30; quick 15: a smaller world to generate, as Localizer.bench --quick)")
    p.add_argument("--seed-base", type=int, default=3000)
    p.add_argument("--timing-repeats", type=int, default=None, help="onboard program runs for timing (5; quick 1)")
    p.add_argument("--oversample", type=float, default=None,
                   help="renderer's angular oversampling of the spherical grid (1.25; quick 1.0, faster)")
    p.add_argument("--kinds", default=None, help="terrain kinds, comma-separated (all)")
    p.add_argument("--hard-methods", default="mi", help="extra methods on the hard set, comma-separated")
    p.add_argument("--out", type=Path, default=Path("bench-results/stereo"))
    p.add_argument("--no-figures", action="store_true")
    args = p.parse_args(list(argv) if argv is not None else None)
    from ..bench import SETS
    from ..synthetic.terrain import KINDS, LEGACY_KINDS
    realistic = not args.legacy
    kinds = tuple(args.kinds.split(",")) if args.kinds else (KINDS if realistic else LEGACY_KINDS)
    per_kind = args.per_kind or (1 if args.quick else 33)
    width = args.width or (320 if args.quick else 640)
    if args.radius is None:
        args.radius = 15.0 if args.quick else 30.0
    if args.oversample is None:
        args.oversample = 1.0 if args.quick else 1.25
    hard = tuple(m for m in args.hard_methods.split(",") if m)
    # realistic: the seed is the case index (its own stream per split, set and kind); legacy: base*(set+1)+i
    jobs = [(kind, i if realistic else args.seed_base * (si + 1) + i, s, args.radius, width, hard,
             i == 0 and si == 0, args.oversample, realistic, args.split, args.compare_original)
            for si, s in enumerate(SETS) for kind in kinds for i in range(per_kind)]
    print(f"{len(jobs)} panoramas at {width}x{width * 3 // 4}, {args.jobs} job(s)", flush=True)
    t0 = time.perf_counter()
    records: list[dict[str, Any]] = []
    args.out.mkdir(parents=True, exist_ok=True)
    partial = open(args.out / "records.partial.jsonl", "w")  # survives an interrupted run

    def done(i: int, rec: dict[str, Any]) -> None:
        records.append(rec)
        partial.write(json.dumps({k: v for k, v in rec.items() if k != "_example"}) + "\n")
        partial.flush()
        _progress(i, len(jobs), rec, t0)

    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as ex:
            for i, rec in enumerate(ex.map(run_case, *zip(*jobs))):
                done(i, rec)
    else:
        for i, j in enumerate(jobs):
            done(i, run_case(*j))
    partial.close()
    wall = time.perf_counter() - t0
    examples = [r.pop("_example") for r in records if "_example" in r]
    methods = list(dict.fromkeys(m for r in records for m in r["methods"]))
    summary = {s: {m: summarise_records([r for r in records if r["set"] == s], m) for m in methods} for s in SETS}
    summary = {s: {m: v for m, v in per.items() if v} for s, per in summary.items()}
    result: dict[str, Any] = {
        "config": {"mode": "realistic" if realistic else "legacy", "split": args.split if realistic else None,
                   "quick": args.quick, "per_kind": per_kind, "panoramas": len(jobs), "width": width,
                   "jobs": args.jobs, "seed_base": args.seed_base, "search_radius_m": args.radius,
                   "oversample": args.oversample,
                   "machine": platform.machine(), "cpus": os.cpu_count(), "wall_s": wall,
                   "load_average_end": os.getloadavg()},
        "summary": summary,
        "by_kind": {s: {k: summarise_records([r for r in records if r["set"] == s and r["kind"] == k], "census")
                        for k in kinds} for s in SETS},
        "bands": {s: band_summary([r for r in records if r["set"] == s]) for s in SETS},
        "bands_five_wedges": band_summary([r for r in records if r["wedges"] == 5]),
        "bands_exact_current": band_summary([dict(r, **r["current_exact"]) for r in records if "current_exact" in r]),
        "bands_exact_original": band_summary([dict(r, **r["original_exact"]) for r in records
                                              if "original_exact" in r]),
        "stages": stage_summary(records),
    }
    _print(result)
    with tempfile.TemporaryDirectory() as d:
        result["onboard_timing"] = onboard_timing(width if args.quick else 640,
                                                  args.timing_repeats or (1 if args.quick else 5), Path(d),
                                                  wedges=2 if args.quick else 5,
                                                  oversample=1.0 if args.quick else 1.25)
    print("onboard program (single core, fresh process):", json.dumps(result["onboard_timing"]), flush=True)
    result["records"] = records
    args.out.mkdir(parents=True, exist_ok=True)
    from .io import write_json_atomic
    write_json_atomic(args.out / "bench.json", result)
    if not args.no_figures:
        from .benchplots import figures
        figures(result, examples, args.out)
    print(markdown_summary(result))
    print(f"wrote {args.out / 'bench.json'}")
    return 0


def markdown_summary(result: dict[str, Any]) -> str:
    """The headline figures as Markdown tables (pasted into Localizer/stereo/README.md)."""
    lines = []
    cols = ("n", "mean_m", "median_m", "p99_m", "max_m", "over_1m", "wrong_unflagged", "flagged_ambiguous")
    lines.append("| set | method | " + " | ".join(cols) + " |")
    lines.append("|---" * (len(cols) + 2) + "|")
    for s, per in result["summary"].items():
        for m, row in per.items():
            cells = [f"{row[c]:.3f}" if isinstance(row[c], float) else str(row[c]) for c in cols]
            lines.append(f"| {s} | {m} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("| set | band | coverage mean | height median abs m | height RMS m (median) | p90 abs m | bias m |")
    lines.append("|---|---|---|---|---|---|---|")
    for s, bands in result["bands"].items():
        for b, v in bands.items():
            f = [v["coverage_mean"], v["height_median_abs_m"], v["height_rms_m_median"],
                 v["height_p90_abs_m_median"], v["height_bias_m_median"]]
            lines.append(f"| {s} | {b} m | " + " | ".join("-" if x is None else f"{x:.3f}" for x in f) + " |")
    lines.append("")
    lines.append("| stage | median s |")
    lines.append("|---|---|")
    for k, v in result["stages"].items():
        lines.append(f"| {k} | {v:.3f} |")
    return "\n".join(lines)


def _progress(i: int, n: int, rec: dict[str, Any], t0: float) -> None:
    c = rec["methods"]["census"]
    print(f"[{i + 1}/{n}] {rec['set']:7s} {rec['kind']:6s} seed {rec['seed']} wedges {rec['wedges']} "
          f"census {c['error_m']:.2f} m{' (flagged)' if c['ambiguous'] else ''} "
          f"coverage {rec['coverage']['1.5-20']:.2f}  {time.perf_counter() - t0:.0f} s", flush=True)


def _print(result: dict[str, Any]) -> None:
    cols = ("n", "mean_m", "median_m", "p99_m", "max_m", "over_1m", "wrong_flagged", "wrong_unflagged",
            "flagged_ambiguous")
    for s, per in result["summary"].items():
        print(f"\n[{s}]  " + "".join(f"{c:>16s}" for c in cols))
        for m, row in per.items():
            print(f"{m:9s}" + "".join(f"{row[c]:16.3f}" if isinstance(row[c], float) else f"{row[c]:16d}"
                                      for c in cols))
        print("bands:", json.dumps(result["bands"][s]))
    print("stages:", json.dumps(result["stages"]), flush=True)


if __name__ == "__main__":
    sys.exit(main())
