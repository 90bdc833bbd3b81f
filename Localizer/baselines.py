"""Baseline appearance similarity measures over all offsets: masked NCC and mutual information.

Both use the same masked-overlap convention as the census matcher: only
pixels valid in both the rover template and the map count at each offset.
Costs are "lower is better" so every method shares the search, sub-pixel and
confidence code.
"""

from __future__ import annotations

import numpy as np

from .fftcorr import Correlator, masked_moments


def ncc_cost_surface(t: np.ndarray, tv: np.ndarray, m: np.ndarray, mv: np.ndarray, *,
                     min_overlap: float = 0.5) -> np.ndarray:
    """1 - masked normalised cross-correlation (Padfield's formulation) for every offset."""
    t = np.where(tv, t - t[tv].mean(), 0.0)
    m = np.where(mv, m - (m[mv].mean() if mv.any() else 0.0), 0.0)
    n, s_t, s_t2, s_m, s_m2, s_tm = masked_moments(t, tv, m, mv)
    with np.errstate(invalid="ignore", divide="ignore"):
        cov = s_tm - s_t * s_m / n
        var_t = s_t2 - s_t ** 2 / n
        var_m = s_m2 - s_m ** 2 / n
        ncc = cov / np.sqrt(np.maximum(var_t * var_m, 0.0))
    bad = (n < max(3.0, min_overlap * tv.sum())) | ~(var_t > 1e-9 * n) | ~(var_m > 1e-9 * n)
    cost = 1.0 - ncc
    cost[bad] = np.nan
    return cost


def _quantise(values: np.ndarray, valid: np.ndarray, bins: int) -> np.ndarray:
    """Equal-population bin index per pixel (-1 where missing)."""
    q = np.full(values.shape, -1, np.int16)
    if valid.any():
        edges = np.quantile(values[valid], np.linspace(0, 1, bins + 1)[1:-1])
        q[valid] = np.searchsorted(edges, values[valid], side="right")
    return q


def mi_cost_surface(t: np.ndarray, tv: np.ndarray, m: np.ndarray, mv: np.ndarray, *,
                    bins: int = 16, min_overlap: float = 0.5) -> np.ndarray:
    """Negative mutual information (nats) of the joint histogram over the overlap, every offset.

    Each joint-histogram cell n_ab(offset) is a correlation of bin indicator
    images; they are accumulated bin by bin so memory stays O(bins x offsets).
    """
    qt, qm = _quantise(t, tv, bins), _quantise(m, mv, bins)
    corr = Correlator(t.shape, m.shape, exact_bound=float(tv.sum()))
    ft = corr.spectra(np.stack([qt == a for a in range(bins)]))
    fm = corr.spectra(np.stack([qm == b for b in range(bins)]))
    out = corr.out_shape
    sum_nlogn = np.zeros(out)
    n_b = np.zeros((bins,) + out)
    n_total = np.zeros(out)
    for a in range(bins):
        n_ab = np.maximum(np.rint(corr.inverse(np.stack([corr.cross(ft[a], f) for f in fm]))), 0.0)  # (bins, out)
        n_a = n_ab.sum(axis=0)
        sum_nlogn += (n_ab * np.log(np.maximum(n_ab, 1.0))).sum(axis=0)
        sum_nlogn -= n_a * np.log(np.maximum(n_a, 1.0))
        n_b += n_ab
        n_total += n_a
    sum_nlogn -= (n_b * np.log(np.maximum(n_b, 1.0))).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mi = sum_nlogn / n_total + np.log(np.maximum(n_total, 1.0))
    cost = -mi
    cost[n_total < max(3.0, min_overlap * tv.sum())] = np.nan
    return cost
