import numpy as np
import pytest

from Localizer.stereo import Rectifier, SGBMOptions, compute_disparity, navcam_rig
from Localizer.stereo.disparity import texture_mask


def _pair(shift: int, sky_rows: int = 40, w: int = 320, h: int = 240, seed: int = 0):
    import cv2
    rng = np.random.default_rng(seed)
    tex = cv2.GaussianBlur(rng.random((h, w + 64)).astype(np.float32), (0, 0), 1.0)
    left = np.clip(128 + (tex - tex.mean()) / tex.std() * 40, 0, 255).astype(np.uint8)
    right = np.roll(left, -shift, axis=1)  # left pixel x matches right pixel x - shift
    left, right = left[:, 32:32 + w].copy(), right[:, 32:32 + w].copy()
    sky = np.clip(150 + rng.normal(0, 0.7, (sky_rows, w)), 0, 255).astype(np.uint8)
    left[:sky_rows] = sky
    right[:sky_rows] = sky
    return left, right


@pytest.fixture(scope="module")
def rect():
    return Rectifier(navcam_rig(320, 240, distortion=False))


def test_sgbm_recovers_a_known_shift_and_masks_sky(rect):
    opts = SGBMOptions()
    left, right = _pair(shift=12)
    d = compute_disparity(left, right, rect, opts)
    body = d[60:, 8:-8]
    ok = np.isfinite(body)
    assert ok.mean() > 0.9
    assert np.median(np.abs(body[ok] - 12.0)) < 0.2
    sky = texture_mask(left, opts.texture_window, opts.texture_threshold, opts.block_size)
    assert sky[:30].all() and not sky[80:].any()


def test_left_padding_keeps_the_left_columns(rect):
    left, right = _pair(shift=12)
    padded = compute_disparity(left, right, rect, SGBMOptions(pad_left=True))
    plain = compute_disparity(left, right, rect, SGBMOptions(pad_left=False))
    n = rect.num_disparities(SGBMOptions())
    cols = slice(16, n - 4)  # columns SGBM leaves empty without padding (but x - d >= 0 here)
    assert np.isfinite(plain[60:, cols]).mean() < 0.05
    assert np.isfinite(padded[60:, cols]).mean() > 0.9
    # a left pixel whose match would fall off the right image is invalid even with padding
    assert not np.isfinite(padded[60:, :10]).any()


def test_out_of_range_disparities_are_masked(rect):
    opts = SGBMOptions(max_range_m=20.0)
    d_min = rect.f * rect.baseline_m / opts.max_range_m  # ~6.5 px at 320 wide
    left, right = _pair(shift=int(np.floor(d_min)) - 2)
    d = compute_disparity(left, right, rect, opts)
    assert np.isfinite(d[60:, 20:-20]).mean() < 0.02
    left, right = _pair(shift=int(np.ceil(d_min)) + 2)
    assert np.isfinite(compute_disparity(left, right, rect, opts)[60:, 20:-20]).mean() > 0.9


def test_num_disparities_covers_the_minimum_range(rect):
    opts = SGBMOptions(min_range_m=1.2)
    n = rect.num_disparities(opts)
    assert n % 16 == 0 and n >= rect.f * rect.baseline_m / 1.2
