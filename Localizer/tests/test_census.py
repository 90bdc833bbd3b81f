"""The fast (FFT) census Hamming distance must equal a brute-force popcount exactly."""

import numpy as np
import pytest

from Localizer.census import NEIGHBOURS, census_transform, hamming_counts


def brute_census_bits(img, valid):
    """Per pixel: 8 (bit, field_valid) pairs straight from the definition."""
    h, w = img.shape
    bits = np.zeros((h, w, 8), bool)
    ok = np.zeros((h, w, 8), bool)
    for y in range(h):
        for x in range(w):
            for k, (dy, dx) in enumerate(NEIGHBOURS):
                yy, xx = y + dy, x + dx
                if valid[y, x] and 0 <= yy < h and 0 <= xx < w and valid[yy, xx]:
                    ok[y, x, k] = True
                    bits[y, x, k] = img[yy, xx] < img[y, x]
    return bits, ok


def brute_hamming(t_img, t_valid, m_img, m_valid):
    tb, tok = brute_census_bits(t_img, t_valid)
    mb, mok = brute_census_bits(m_img, m_valid)
    h, w = t_img.shape
    oh, ow = m_img.shape[0] - h + 1, m_img.shape[1] - w + 1
    ham = np.zeros((oh, ow), np.int64)
    cnt = np.zeros((oh, ow), np.int64)
    for dy in range(oh):
        for dx in range(ow):
            both = tok & mok[dy:dy + h, dx:dx + w]
            ham[dy, dx] = np.count_nonzero((tb != mb[dy:dy + h, dx:dx + w]) & both)
            cnt[dy, dx] = np.count_nonzero(both)
    return ham, cnt


def test_census_codes_match_definition():
    rng = np.random.default_rng(1)
    img = rng.integers(0, 4, (9, 11)).astype(float)  # few levels: many ties
    valid = rng.random(img.shape) > 0.3
    codes = census_transform(img, valid)
    bits, ok = brute_census_bits(img, valid)
    assert np.array_equal(codes != 0, np.moveaxis(ok, 2, 0))
    assert np.array_equal(codes == 1, np.moveaxis(bits & ok, 2, 0))


@pytest.mark.parametrize("seed", range(6))
def test_fast_hamming_equals_brute_force_with_missing_data(seed):
    rng = np.random.default_rng(seed)
    h, w = rng.integers(5, 12, 2)
    oh, ow = rng.integers(3, 10, 2)
    levels = int(rng.integers(3, 50))
    t = rng.integers(0, levels, (h, w)).astype(float)
    m = rng.integers(0, levels, (h + oh - 1, w + ow - 1)).astype(float)
    tv = rng.random(t.shape) > rng.uniform(0.0, 0.5)
    mv = rng.random(m.shape) > rng.uniform(0.0, 0.5)
    if seed % 3 == 0:
        mv[:] = True  # exercises the constant-N shortcut
    ham, cnt = hamming_counts(census_transform(t, tv), census_transform(m, mv))
    ham_ref, cnt_ref = brute_hamming(t, tv, m, mv)
    assert np.array_equal(cnt, cnt_ref)
    assert np.array_equal(ham, ham_ref)


def test_fast_hamming_exact_at_flight_size():
    """Float32 spectra must still round to exact counts for a 200x200 template."""
    rng = np.random.default_rng(7)
    t = rng.normal(size=(200, 200))
    tv = rng.random(t.shape) > 0.4
    m = rng.normal(size=(212, 209))
    mv = rng.random(m.shape) > 0.2
    tc, mc = census_transform(t, tv), census_transform(m, mv)
    ham, cnt = hamming_counts(tc, mc)
    for dy, dx in [(0, 0), (5, 3), (12, 9), (7, 0)]:
        win = mc[:, dy:dy + 200, dx:dx + 200]
        both = (tc != 0) & (win != 0)
        assert cnt[dy, dx] == both.sum()
        assert ham[dy, dx] == ((tc != win) & both).sum()
