"""Bring the rover orthomosaic onto the map's pixel grid.

The orthomosaic is in true metres; the map's easting is stretched by the
easting scale k (geometry.easting_scale) and its resolution may be coarser
(e.g. a 0.5 m appearance map).  Resampling keeps the rover at the centre of
the grid and treats missing data as missing, never as zero.
"""

from __future__ import annotations

import numpy as np

from .gridinterp import bilinear_grid, box_filter

# Skip resampling when the largest displacement it would cause stays under
# this fraction of a pixel: interpolation would only blur the template.
_NEGLIGIBLE_PX = 0.02


def to_map_grid(image: np.ndarray, valid: np.ndarray, src_res: float, dst_res: float,
                k_east: float) -> tuple[np.ndarray, np.ndarray]:
    """Resample a rover-centred grid to ``dst_res`` map metres per pixel.

    Rows keep true scale; columns are stretched by ``k_east``.  Returns
    (values float32, valid bool) of a grid again centred on the rover.
    """
    h, w = image.shape
    f = dst_res / src_res
    ho = int(np.ceil(h / f))
    wo = int(np.ceil(w * k_east / f))
    if abs(f - 1) < 1e-9 and ho == h and wo == w and abs(k_east - 1) * w / 2 < _NEGLIGIBLE_PX:
        return np.where(valid, image, np.nan).astype(np.float32), valid.copy()
    vals = np.where(valid, image, 0.0).astype(np.float64)
    wts = valid.astype(np.float64)
    box = int(round(f))
    if box >= 2:
        # Area-average before sampling so a coarser map is compared with a
        # comparably blurred template, not with aliased samples.
        vals = box_filter(vals, box)
        wts = box_filter(wts, box)
    rows = h / 2 + (np.arange(ho) + 0.5 - ho / 2) * f - 0.5
    cols = w / 2 + (np.arange(wo) + 0.5 - wo / 2) * f / k_east - 0.5
    v = bilinear_grid(vals, rows, cols, mode="constant")
    wgt = bilinear_grid(wts, rows, cols, mode="constant")
    ok = wgt > (0.5 if box >= 2 else 0.999)
    out = np.full(v.shape, np.nan, np.float32)
    out[ok] = (v[ok] / wgt[ok]).astype(np.float32)
    return out, ok


def extract(array: np.ndarray, valid: np.ndarray, row0: int, col0: int, nrows: int, ncols: int
            ) -> tuple[np.ndarray, np.ndarray]:
    """A window of ``array`` starting at (row0, col0), padded as missing outside it."""
    out = np.zeros((nrows, ncols), np.float64)
    ok = np.zeros((nrows, ncols), bool)
    h, w = array.shape
    r1, r2 = max(row0, 0), min(row0 + nrows, h)
    c1, c2 = max(col0, 0), min(col0 + ncols, w)
    if r1 < r2 and c1 < c2:
        src = array[r1:r2, c1:c2]
        sv = valid[r1:r2, c1:c2]
        out[r1 - row0:r2 - row0, c1 - col0:c2 - col0] = np.where(sv, src, 0)
        ok[r1 - row0:r2 - row0, c1 - col0:c2 - col0] = sv
    return out, ok


def valid_bbox(valid: np.ndarray) -> tuple[int, int, int, int]:
    """(r1, r2, c1, c2) bounding box of the valid pixels (exclusive ends)."""
    rows = np.flatnonzero(valid.any(axis=1))
    cols = np.flatnonzero(valid.any(axis=0))
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1
