"""The onboard program's path is free of SciPy (half a second of CPU to import), and what replaced it
computes what SciPy computed: bilinear grid sampling, the box filter, FFT correlations."""
import subprocess
import sys

import numpy as np
import pytest
from scipy import ndimage, signal

from Localizer.fftcorr import FLOAT32_EXACT_LIMIT, Correlator, masked_moments
from Localizer.gridinterp import bilinear_grid, box_filter


def test_the_onboard_program_imports_no_scipy():
    code = ("import sys, Localizer.onboard, Localizer.matcher, Localizer.mappackage, Localizer.relight, "
            "Localizer.stereo.pipeline, Localizer.stereo.panorama; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'scipy'))")
    out = subprocess.run([sys.executable, "-E", "-s", "-B", "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.parametrize("mode", ["constant", "nearest"])
def test_bilinear_grid_is_scipys_map_coordinates_of_order_1(mode):
    rng = np.random.default_rng(5)
    for _ in range(100):
        h, w = rng.integers(1, 30, 2)
        a = rng.random((h, w))
        rows = np.concatenate([rng.uniform(-2, h + 1, 20), [0, h - 1, h - 1 + 1e-9, -1e-9]])
        cols = np.concatenate([rng.uniform(-2, w + 1, 20), [0, w - 1]])
        rr, cc = np.meshgrid(rows, cols, indexing="ij")
        expected = ndimage.map_coordinates(a, [rr, cc], order=1, mode=mode, cval=0.0)
        np.testing.assert_allclose(bilinear_grid(a, rows, cols, mode=mode), expected, rtol=0, atol=1e-13)
    with pytest.raises(ValueError, match="mode"):
        bilinear_grid(a, rows, cols, mode="wrap")


@pytest.mark.parametrize("size", [2, 3, 4, 5])
def test_box_filter_is_scipys_uniform_filter_with_zeros_beyond(size):
    a = np.random.default_rng(size).random((23, 31))
    np.testing.assert_allclose(box_filter(a, size), ndimage.uniform_filter(a, size, mode="constant"),
                               rtol=0, atol=1e-13)


def test_float32_correlations_round_to_the_exact_counts_up_to_the_limit():
    # Census-like +-1 codes whose sums reach the float32 limit: every offset's rounded count is exact.
    rng = np.random.default_rng(3)
    t = rng.choice(np.array([-1, 1], np.int8), (8, 180, 180))
    m = rng.choice(np.array([-1, 1], np.int8), (8, 220, 220))
    assert t.size < FLOAT32_EXACT_LIMIT
    c = Correlator(t.shape[1:], m.shape[1:], exact_bound=t.size)
    assert c.dtype == np.float32
    got = np.rint(c.correlate_sum(c.template_spectra(t), c.spectra(m))).astype(np.int64)
    exact = sum(signal.correlate(m[k].astype(np.int64), t[k].astype(np.int64), mode="valid", method="direct")
                for k in range(8))
    assert np.array_equal(got, exact)
    threaded = Correlator(t.shape[1:], m.shape[1:], exact_bound=t.size, workers=2)
    assert np.array_equal(np.rint(threaded.correlate_sum(threaded.template_spectra(t), threaded.spectra(m))), got)


def test_masked_moments_match_direct_sums():
    rng = np.random.default_rng(4)
    tv, mv = rng.random((9, 11)) > 0.3, rng.random((20, 25)) > 0.3
    t, m = rng.random((9, 11)) * tv, rng.random((20, 25)) * mv
    n, st, stt, sm, smm, stm = masked_moments(t, tv, m, mv)
    for dy, dx in ((0, 0), (5, 7), (11, 14)):
        win, wv = m[dy:dy + 9, dx:dx + 11], mv[dy:dy + 9, dx:dx + 11]
        both = tv & wv
        assert n[dy, dx] == both.sum()
        np.testing.assert_allclose([st[dy, dx], stt[dy, dx], sm[dy, dx], smm[dy, dx], stm[dy, dx]],
                                   [(t * wv).sum(), (t * t * wv).sum(), (win * tv).sum(), (win * win * tv).sum(),
                                    (t * win).sum()], atol=1e-10)
