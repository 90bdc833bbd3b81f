"""A small procedural terrain (rolling ground, rocks, albedo texture) for tests and demos.

The benchmark renders the core's synthetic worlds; this exists so the renderer and the stereo pipeline can
be tested on "any DEM" without depending on that generator.
"""
from __future__ import annotations

import cv2
import numpy as np

from .terrain import Terrain


def _fbm(rng: np.random.Generator, shape: tuple[int, int], octaves: int, base_cells: int) -> np.ndarray:
    out = np.zeros(shape, np.float32)
    amp, cells = 1.0, base_cells
    for _ in range(octaves):
        small = rng.standard_normal((max(2, shape[0] // cells), max(2, shape[1] // cells))).astype(np.float32)
        out += amp * cv2.resize(small, (shape[1], shape[0]), interpolation=cv2.INTER_CUBIC)
        amp *= 0.5
        cells = max(1, cells // 2)
    return out


def rocky_plain(size_m: float = 80.0, res_m: float = 0.05, seed: int = 0, rocks_per_100m2: float = 6.0,
                origin: tuple[float, float] | None = None) -> Terrain:
    """Gentle undulations (~0.3 m), hemispherical rocks 0.2-1 m across, and albedo texture."""
    rng = np.random.default_rng(seed)
    n = int(round(size_m / res_m))
    shape = (n, n)
    dem = 0.3 * _fbm(rng, shape, 6, max(4, int(8.0 / res_m)))
    # Broad tone variations plus pebble-scale speckle: stereo needs texture at the pixel scale.
    alb = 0.22 + 0.04 * _fbm(rng, shape, 7, max(4, int(4.0 / res_m)))
    alb += 0.03 * cv2.GaussianBlur(rng.standard_normal(shape).astype(np.float32), (0, 0), 1.0) / 0.28
    count = int(rocks_per_100m2 * size_m * size_m / 100.0)
    yy, xx = np.mgrid[0:n, 0:n]
    for _ in range(count):
        r_m = float(rng.uniform(0.1, 0.5))
        cy, cx = rng.uniform(0, n, 2)
        rad = r_m / res_m
        y0, y1 = int(max(0, cy - rad - 1)), int(min(n, cy + rad + 2))
        x0, x1 = int(max(0, cx - rad - 1)), int(min(n, cx + rad + 2))
        d2 = ((yy[y0:y1, x0:x1] - cy) ** 2 + (xx[y0:y1, x0:x1] - cx) ** 2) / rad ** 2
        bump = 0.7 * r_m * np.sqrt(np.clip(1.0 - d2, 0.0, None))
        patch = dem[y0:y1, x0:x1]
        dem[y0:y1, x0:x1] = np.where(d2 < 1.0, np.maximum(patch, float(np.median(patch)) + bump), patch)
        alb[y0:y1, x0:x1] = np.where(d2 < 1.0, alb[y0:y1, x0:x1] + float(rng.uniform(-0.06, 0.08)),
                                     alb[y0:y1, x0:x1])
    if origin is None:
        origin = (-size_m / 2.0, size_m / 2.0)
    return Terrain(dem, np.clip(alb, 0.02, 0.9), res_m, origin)
