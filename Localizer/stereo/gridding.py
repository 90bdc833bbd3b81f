"""Point cloud -> rover-centred orthomosaic grids (0.25 m appearance, 1 m DEM). Missing cells stay NaN.

The grid is north-up with rows running south and the rover (site origin) at the grid centre point, i.e.
(H * res / 2, W * res / 2) from the top-left corner, matching ``Localizer.Orthomosaic``.
"""
from __future__ import annotations

import numpy as np


def grid_size(radius_m: float, res_m: float) -> int:
    return int(2 * np.ceil(radius_m / res_m - 1e-9))


def cell_index(e: np.ndarray, n: np.ndarray, size: int, res_m: float) -> tuple[np.ndarray, np.ndarray]:
    half = size * res_m / 2.0
    col = np.floor((e + half) / res_m).astype(np.int64)
    row = np.floor((half - n) / res_m).astype(np.int64)
    return row, col


def mean_grid(e: np.ndarray, n: np.ndarray, values: np.ndarray, *, radius_m: float, res_m: float,
              weights: np.ndarray | None = None, min_count: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Weighted mean of ``values`` per cell (NaN where fewer than ``min_count`` points) and the counts."""
    size = grid_size(radius_m, res_m)
    row, col = cell_index(e, n, size, res_m)
    inside = (row >= 0) & (row < size) & (col >= 0) & (col < size)
    flat = row[inside] * size + col[inside]
    w = np.ones(flat.size) if weights is None else np.asarray(weights, np.float64)[inside]
    wsum = np.bincount(flat, weights=w, minlength=size * size)
    vsum = np.bincount(flat, weights=w * np.asarray(values, np.float64)[inside], minlength=size * size)
    count = np.bincount(flat, minlength=size * size)
    out = np.full(size * size, np.nan)
    ok = (count >= min_count) & (wsum > 0)
    out[ok] = vsum[ok] / wsum[ok]
    return out.reshape(size, size).astype(np.float32), count.reshape(size, size)


def cell_centres(size: int, res_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Site (e, n) of every cell centre, each (size, size)."""
    half = size * res_m / 2.0
    c = -half + (np.arange(size) + 0.5) * res_m
    return np.meshgrid(c, -c)


def ring_coverage(valid: np.ndarray, res_m: float, bands: list[tuple[float, float]]) -> dict[str, float]:
    """Fraction of cells filled within each range band (cell centres by distance from the rover)."""
    e, n = cell_centres(valid.shape[0], res_m)
    r = np.hypot(e, n)
    out = {}
    for lo, hi in bands:
        sel = (r >= lo) & (r < hi)
        out[f"{lo:g}-{hi:g}"] = float(valid[sel].mean()) if sel.any() else float("nan")
    return out


def median_grid(e: np.ndarray, n: np.ndarray, values: np.ndarray, *, radius_m: float, res_m: float,
                min_count: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Median of ``values`` per cell (NaN where fewer than ``min_count`` points) and the counts.

    For heights: a few stereo mismatches in a 1 m cell would drag a mean by metres, a median not.
    """
    size = grid_size(radius_m, res_m)
    row, col = cell_index(e, n, size, res_m)
    inside = (row >= 0) & (row < size) & (col >= 0) & (col < size)
    flat = row[inside] * size + col[inside]
    vals = np.asarray(values, np.float64)[inside]
    order = np.lexsort((vals, flat))
    flat, vals = flat[order], vals[order]
    count = np.bincount(flat, minlength=size * size)
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    out = np.full(size * size, np.nan)
    ok = count >= max(1, min_count)
    lo = start[ok] + (count[ok] - 1) // 2
    hi = start[ok] + count[ok] // 2
    out[ok] = 0.5 * (vals[lo] + vals[hi])
    return out.reshape(size, size).astype(np.float32), count.reshape(size, size)
