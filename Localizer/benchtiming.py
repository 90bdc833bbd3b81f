"""Timing, memory and map sizes of the localizer, measured honestly.

``fresh_timing`` runs ``python -m Localizer.benchtiming`` in a fresh process with one thread (OMP, BLAS and
OpenCV threads 1), so no warm cache, import or memory of the benchmark process is counted; peak memory is
the child's own VmHWM (``ru_maxrss`` would report a parent's peak, carried across fork and exec).
Wall time and process CPU time are both reported: on a shared machine the CPU time is the fairer
single-core figure.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
ROOT = Path(__file__).resolve().parent.parent


def vm_hwm_mb() -> float:
    """Peak resident memory of this process (MB)."""
    from .onboard import peak_memory_mb
    return peak_memory_mb()


def _time(fn, reps: int) -> tuple[float, float]:
    ts, cs = [], []
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        ts.append(time.perf_counter() - t0)
        cs.append(time.process_time() - c0)
    return float(np.median(ts)), float(np.median(cs))


def measure(quick: bool) -> dict[str, Any]:
    """Median runtimes of each method at 30 m (census also at 100 m, with map holes and relit)."""
    import cv2
    cv2.setNumThreads(1)  # the FFTs are OpenCV's, whose own thread pool would share the work out
    from . import match
    from .model import OrbitalMap
    from .synthetic import make_case
    reps = 3 if quick else 15
    case = make_case("rocky", 9001)
    out: dict[str, Any] = {"ortho_shape": list(case.ortho.appearance.shape),
                           "ortho_valid_px": int(case.ortho.appearance_valid.sum()), "repeats": reps,
                           "after_setup_rss_mb": vm_hwm_mb()}
    methods = ("census", "ncc", "dem") if quick else ("census", "ncc", "mi", "dem")
    for method in methods:
        wall, cpu = _time(lambda: match(case.orbital, case.ortho, prior=case.prior, search_radius_m=30.0,
                                        method=method), 1 if method == "mi" else reps)
        out[f"{method}_30m_median_s"], out[f"{method}_30m_cpu_median_s"] = wall, cpu
    if not quick:
        m = case.orbital
        holes = m.appearance_valid.copy()
        holes[: holes.shape[0] // 3] = False  # a masked band crossing the search window
        holed = OrbitalMap(m.appearance, m.dem, origin=m.origin, appearance_valid=holes, sun=m.sun)
        for label, orb, opts in (("census_30m_holes", holed, {}), ("census_30m_relit", m, {"relight": True})):
            wall, cpu = _time(lambda: match(orb, case.ortho, prior=case.prior, search_radius_m=30.0, **opts), reps)
            out[f"{label}_median_s"], out[f"{label}_cpu_median_s"] = wall, cpu
        out.update(_census_100m(max(3, reps // 3)))
    out["process_peak_rss_mb"] = vm_hwm_mb()
    return out


def _big_case():
    from .synthetic.orbital import render_orbital
    from .synthetic.rover import render_rover
    from .synthetic.terrain import make_world
    world = make_world("rocky", 9002, size_m=340.0, res_m=0.25)
    orbital = render_orbital(world, seed=9002)
    e_min, e_max, n_min, n_max = orbital.bounds()
    truth = ((e_min + e_max) / 2, (n_min + n_max) / 2)
    ortho = render_rover(world, truth, sun=(260.0, 45.0), seed=9002)
    return orbital, ortho, truth, (truth[0] + 30.0, truth[1] - 35.0)


def _census_100m(reps: int) -> dict[str, Any]:
    from . import match
    orbital, ortho, truth, prior = _big_case()
    errs = []

    def run() -> None:
        r = match(orbital, ortho, prior=prior, search_radius_m=100.0)
        errs.append(math.hypot(r.easting - truth[0], r.northing - truth[1]))
    wall, cpu = _time(run, reps)
    out = {"census_100m_median_s": wall, "census_100m_cpu_median_s": cpu, "census_100m_error_m": float(np.median(errs))}
    out.update(_peak_memory(orbital, ortho, prior))
    return out


def _peak_memory(orbital: Any, ortho: Any, prior: tuple[float, float]) -> dict[str, Any]:
    """Peak memory of another fresh process that loads a map package and runs one 100 m census match,
    as the onboard process would (the paper's 0.5 GB budget)."""
    from .mappackage import save_map_package
    from .orthoio import save_orthomosaic
    with tempfile.TemporaryDirectory() as d:
        save_map_package(Path(d) / "map.lmap", orbital)
        save_orthomosaic(Path(d) / "ortho.npz", ortho)
        code = ("import sys\n"
                "from Localizer.onboard import peak_memory_mb\n"
                "from Localizer.mappackage import load_map_package\n"
                "from Localizer.orthoio import load_orthomosaic\n"
                "from Localizer import match\n"
                "r0 = peak_memory_mb()\n"
                "m = load_map_package(sys.argv[1]); o = load_orthomosaic(sys.argv[2])\n"
                f"match(m, o, prior={tuple(prior)!r}, search_radius_m=100.0)\n"
                "print(r0, peak_memory_mb())\n")
        p = subprocess.run([sys.executable, "-c", code, str(Path(d) / "map.lmap"), str(Path(d) / "ortho.npz")],
                           capture_output=True, text=True, cwd=ROOT, check=True,
                           env=dict(os.environ, **SINGLE_THREAD_ENV))
    r0, r1 = (float(x) for x in p.stdout.split())
    return {"match_100m_peak_rss_mb": r1, "after_imports_rss_mb": r0, "map_shape": list(orbital.shape)}


def fresh_timing(quick: bool) -> dict[str, Any]:
    """``measure`` in a fresh single-threaded process; the load average before and after is recorded."""
    load0 = os.getloadavg()
    cmd = [sys.executable, "-m", "Localizer.benchtiming"] + (["--quick"] if quick else [])
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=dict(os.environ, **SINGLE_THREAD_ENV))
    if p.returncode != 0:
        raise RuntimeError(f"timing process failed: {p.stderr.strip()[-500:]}")
    out = json.loads(p.stdout.strip().splitlines()[-1])
    out["load_average_before"], out["load_average_after"] = load0, os.getloadavg()
    out["fresh_process"] = True
    return out


def map_sizes(quick: bool) -> dict[str, Any]:
    """Map package sizes for a multi-kilometre route (0.25 m and 0.5 m appearance).

    ``quick`` (the tests' mode) does the same on a 100 m x 200 m map masked 50 m around the route (so some
    of the map is still masked off): it checks that every step runs, not the sizes."""
    from .mappackage import save_map_package
    from .mapprep import package_sizes, prepare_map
    from .synthetic.orbital import render_orbital
    from .synthetic.terrain import make_world
    h, w = (100.0, 200.0) if quick else (1000.0, 2000.0)
    mask_radius_m = 50.0 if quick else 100.0
    world = make_world("rocky", 77, size_m=(h, w), res_m=0.25)
    orbital = render_orbital(world, seed=77)
    e0, n0 = orbital.origin
    frac = np.array([[0.05, 0.9], [0.3, 0.1], [0.55, 0.85], [0.8, 0.15], [0.95, 0.6]])
    route = np.stack([e0 + frac[:, 0] * w, n0 - frac[:, 1] * h], axis=1)
    length = float(np.hypot(*np.diff(route, axis=0).T).sum())
    out: dict[str, Any] = {"route_length_m": length, "map_extent_m": [h, w], "mask_radius_m": mask_radius_m,
                           "raw_bytes": int(orbital.appearance.nbytes + orbital.dem.size * 2)}
    for label, reduce in (("0.25m", None), ("0.5m", 0.5)):
        t0 = time.perf_counter()
        prep = prepare_map(orbital, route, mask_radius_m=mask_radius_m, reduce_to_m=reduce)
        with tempfile.TemporaryDirectory() as d:
            size = save_map_package(Path(d) / "map.lmap", prep)
        sizes = package_sizes(prep)
        out[label] = {"package_bytes": size, "jxl_image_bytes": sizes["jxl"], "png_image_bytes": sizes["png"],
                      "kept_fraction": float(prep.appearance_valid.mean()),
                      "seconds": time.perf_counter() - t0}
    return out


if __name__ == "__main__":  # run by fresh_timing with SINGLE_THREAD_ENV set before numpy loads
    print(json.dumps(measure("--quick" in sys.argv[1:])))
