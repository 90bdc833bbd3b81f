"""The modified 3x3 census transform and its masked, normalised Hamming distance.

Each pixel gets 8 ternary fields, one per neighbour: +1 when the neighbour is
darker than the centre (bit set), -1 when it is not (bit clear, so a tie is 0
both ways), and 0 when the centre or the neighbour is missing.  For two
aligned pixels the product of the fields is +1 for agreeing bits, -1 for
differing bits and 0 when either is missing, hence over all fields valid in
both images

    C = sum_k corr(c_rover_k, c_map_k) = agree - differ
    N = sum_k corr(|c_rover_k|, |c_map_k|) = agree + differ
    Hamming H = (N - C) / 2,   score = H / N.

Both sums are computed for every offset at once with FFTs (fftcorr).
"""

from __future__ import annotations

import numpy as np

from .fftcorr import Correlator

NEIGHBOURS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


def census_transform(image: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Ternary census codes, shape (8, H, W), int8; neighbours outside the image are missing."""
    h, w = image.shape
    # integer images are exact in float32; float images keep their precision
    dtype = image.dtype if image.dtype.kind == "f" else np.float32
    img = np.zeros((h + 2, w + 2), dtype)
    img[1:-1, 1:-1] = np.where(valid, image, 0)
    val = np.zeros((h + 2, w + 2), bool)
    val[1:-1, 1:-1] = valid
    centre = img[1:-1, 1:-1]
    codes = np.empty((8, h, w), np.int8)
    nv = np.empty((h, w), bool)
    for k, (dy, dx) in enumerate(NEIGHBOURS):
        c = codes[k]
        np.less(img[1 + dy:1 + dy + h, 1 + dx:1 + dx + w], centre, out=c, casting="unsafe")
        c <<= 1
        c -= 1  # +1 darker neighbour, -1 otherwise
        np.logical_and(val[1 + dy:1 + dy + h, 1 + dx:1 + dx + w], valid, out=nv)
        c *= nv  # 0 where either is missing
    return codes


def hamming_counts(t_codes: np.ndarray, m_codes: np.ndarray, *, workers: int = 1
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Mismatch count H and valid-field count N (int64) for every valid offset.

    ``t_codes`` (8, h, w) are the rover template codes, ``m_codes`` (8, Hr, Wr)
    the map region codes; output shape (Hr - h + 1, Wr - w + 1).
    """
    t_valid = (t_codes != 0)
    total = int(t_valid.sum())
    corr = Correlator(t_codes.shape[1:], m_codes.shape[1:], exact_bound=total, workers=workers)
    c = np.rint(corr.correlate_sum(corr.template_spectra(t_codes), corr.spectra(m_codes))).astype(np.int64)
    if np.all(m_codes != 0):
        # Without holes in the map every template field finds a valid partner,
        # so N is constant and the second set of correlations can be skipped.
        n = np.full(c.shape, total, np.int64)
    else:
        n = np.rint(corr.correlate_sum(corr.template_spectra(t_valid), corr.spectra(m_codes != 0))).astype(np.int64)
    return (n - c) // 2, n
