"""Bilinear sampling on a separable grid and a box filter, in NumPy alone.

The onboard program imports nothing it does not need: SciPy's ``ndimage`` (and through it
``scipy.special``) cost about half a second of CPU to import, a sixth of the program's whole run, for two
calls these functions make with the same arithmetic (``map_coordinates(order=1)`` with ``mode="constant"``
or ``"nearest"`` at the points of a row x column grid, and ``uniform_filter(mode="constant")``); the tests
compare them with SciPy's.
"""
from __future__ import annotations

import numpy as np


def _axis(coords: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Lower neighbour, upper neighbour, weight of the upper one, and whether inside [0, n - 1]."""
    c = np.asarray(coords, np.float64)
    inside = (c >= 0) & (c <= n - 1)
    c = np.clip(c, 0, n - 1)
    lo = np.minimum(np.floor(c).astype(np.intp), max(n - 2, 0))
    hi = np.minimum(lo + 1, n - 1)
    return lo, hi, c - lo, inside


def bilinear_grid(array: np.ndarray, rows: np.ndarray, cols: np.ndarray, *, mode: str,
                  cval: float = 0.0) -> np.ndarray:
    """``array`` sampled at every (rows[i], cols[j]) by bilinear interpolation (pixel centres at integers).

    ``mode="nearest"`` extends the array by its edge values; ``mode="constant"`` gives ``cval`` at any
    point outside [0, n - 1] on either axis (no interpolation towards the constant), as SciPy's
    ``map_coordinates(order=1)`` does."""
    if mode not in ("nearest", "constant"):
        raise ValueError(f"mode must be 'nearest' or 'constant', got {mode!r}")
    a = np.asarray(array, np.float64)
    r0, r1, tr, in_r = _axis(rows, a.shape[0])
    c0, c1, tc, in_c = _axis(cols, a.shape[1])
    top = a[r0][:, c0] * (1.0 - tc) + a[r0][:, c1] * tc
    bottom = a[r1][:, c0] * (1.0 - tc) + a[r1][:, c1] * tc
    out = top * (1.0 - tr)[:, None] + bottom * tr[:, None]
    if mode == "constant":
        out[~in_r, :] = cval
        out[:, ~in_c] = cval
    return out


def box_filter(array: np.ndarray, size: int) -> np.ndarray:
    """Mean over a ``size`` x ``size`` window, zeros beyond the edges (SciPy's
    ``uniform_filter(mode="constant")``: the window of output i starts at i - size // 2)."""
    out = np.asarray(array, np.float64)
    for axis in (0, 1):
        n = out.shape[axis]
        pad = [(0, 0), (0, 0)]
        pad[axis] = (size // 2 + 1, size - 1 - size // 2)
        c = np.cumsum(np.pad(out, pad), axis=axis)
        out = (np.take(c, np.arange(size, size + n), axis=axis) - np.take(c, np.arange(n), axis=axis)) / size
    return out
