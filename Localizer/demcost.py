"""DEM term: sum of squared differences with the unknown elevation offset removed.

The rover DEM has an unknown vertical offset against the map, so for each
placement the best offset (the mean difference over the overlap) is removed:
SSD0 = sum d^2 - (sum d)^2 / n with d = map - rover.  All sums over the
masked overlap are correlations (fftcorr), six of them from three spectra per
image.  The cost is the RMS residual in metres.
"""

from __future__ import annotations

import numpy as np

from .fftcorr import masked_moments


def dem_rms_surface(t: np.ndarray, tv: np.ndarray, m: np.ndarray, mv: np.ndarray, *,
                    min_overlap: float = 0.5) -> np.ndarray:
    """RMS residual (m) after offset removal for every valid placement; NaN if overlap too small."""
    # Centre both before squaring: absolute Mars elevations (-2500 m) would
    # otherwise cancel catastrophically in the sums.
    t = np.where(tv, t - t[tv].mean(), 0.0)
    mm = m[mv].mean() if mv.any() else 0.0
    m = np.where(mv, m - mm, 0.0)
    n, s_t, s_t2, s_m, s_m2, s_tm = masked_moments(t, tv, m, mv)
    need = max(3.0, min_overlap * tv.sum())
    with np.errstate(invalid="ignore", divide="ignore"):
        ssd = s_m2 - 2 * s_tm + s_t2 - (s_m - s_t) ** 2 / n
        rms = np.sqrt(np.maximum(ssd, 0.0) / n)
    rms[n < need] = np.nan
    return rms
