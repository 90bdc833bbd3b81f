"""Sub-pixel refinement: a 2-D quadratic fitted to the 3x3 scores around the best."""

from __future__ import annotations

import numpy as np

_YY, _XX = np.mgrid[-1:2, -1:2]
# Design matrix of f = c0 + c1 x + c2 y + c3 x^2 + c4 x y + c5 y^2 on the 3x3 grid.
_A = np.stack([np.ones(9), _XX.ravel(), _YY.ravel(), _XX.ravel() ** 2,
               (_XX * _YY).ravel(), _YY.ravel() ** 2], axis=1).astype(np.float64)
_PINV = np.linalg.pinv(_A)


def quadratic_peak(surface: np.ndarray, i: int, j: int) -> tuple[float, float, np.ndarray | None]:
    """(dy, dx) sub-pixel correction of the minimum at (i, j) and the fitted Hessian.

    Falls back to independent 1-D parabolas (or no correction) when the 3x3
    patch is incomplete or the fitted quadric is not a minimum nearby.
    """
    h, w = surface.shape
    if 1 <= i < h - 1 and 1 <= j < w - 1:
        patch = surface[i - 1:i + 2, j - 1:j + 2]
        if np.all(np.isfinite(patch)):
            c = _PINV @ patch.ravel()
            hess = np.array([[2 * c[5], c[4]], [c[4], 2 * c[3]]])  # (y, x) order
            if np.all(np.linalg.eigvalsh(hess) > 0):
                dy, dx = np.linalg.solve(hess, -np.array([c[2], c[1]]))
                if abs(dy) <= 1.0 and abs(dx) <= 1.0:
                    return float(dy), float(dx), hess
    return _parabola(surface, i, j, axis=0), _parabola(surface, i, j, axis=1), None


def _parabola(s: np.ndarray, i: int, j: int, axis: int) -> float:
    if axis == 0:
        if not (1 <= i < s.shape[0] - 1):
            return 0.0
        a, b, c = s[i - 1, j], s[i, j], s[i + 1, j]
    else:
        if not (1 <= j < s.shape[1] - 1):
            return 0.0
        a, b, c = s[i, j - 1], s[i, j], s[i, j + 1]
    den = a - 2 * b + c
    if not (np.isfinite(den) and den > 0):
        return 0.0
    return float(np.clip(0.5 * (a - c) / den, -0.5, 0.5))
