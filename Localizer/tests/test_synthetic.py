"""Synthetic data is deterministic and has the properties the benchmark relies on."""

import numpy as np
import pytest

from Localizer.synthetic import KINDS, make_case, make_world
from Localizer.synthetic.cases import case_suns, sun_azimuth_difference_deg


@pytest.mark.parametrize("kind", KINDS)
def test_world_deterministic_and_distinct(kind):
    a, b = make_world(kind, 3, size_m=40.0), make_world(kind, 3, size_m=40.0)
    c = make_world(kind, 4, size_m=40.0)
    assert np.array_equal(a.dem, b.dem) and np.array_equal(a.albedo, b.albedo)
    assert not np.array_equal(a.dem, c.dem)
    assert a.dem.shape == (320, 320) and a.res_m == 0.125 and len(a.origin) == 2


def test_world_rectangular_and_tracks():
    w = make_world("tracks", 1, size_m=(40.0, 64.0))
    assert w.dem.shape == (320, 512)
    dem_orb, alb_orb = w.orbital_surface()
    assert (w.dem <= dem_orb).all() and (w.dem < dem_orb - 0.01).any()  # fresh tracks are dug in
    assert w.track_path.shape[1] == 2


def test_terrain_kinds_differ_in_texture():
    std = {k: float(make_world(k, 1, size_m=40.0).albedo.std()) for k in KINDS}
    assert std["plains"] < std["rocky"] / 3 and std["dunes"] < std["rocky"] / 3


def test_rover_view_properties(rocky_case):
    o = rocky_case.ortho
    h, w = o.appearance.shape
    assert (h, w) == (200, 200)
    yy, xx = np.mgrid[0:h, 0:w]
    r = np.hypot(yy + 0.5 - h / 2, xx + 0.5 - w / 2) * o.res_m
    assert not o.appearance_valid[r < 1.5].any()      # hole under the rover
    assert not o.appearance_valid[r > 23.0].any()     # range limit
    assert 0.25 < o.appearance_valid[r < 20].mean() < 0.95  # viewshed and wedge gaps
    assert np.nanstd(o.dem) > 0 and o.sun is not None
    c2 = make_case("rocky", 11)
    assert np.array_equal(c2.ortho.appearance, o.appearance, equal_nan=True)


def test_hard_case_has_large_sun_change(plains_case):
    # case_suns draws what make_case draws (checked on the session's nominal case and one hard case),
    # without rendering the other cases
    assert case_suns(12) == (plains_case.map_sun, plains_case.rover_sun)
    hard = make_case("plains", 0, max_sun_azimuth_diff_deg=180.0)
    assert case_suns(0, max_sun_azimuth_diff_deg=180.0) == (hard.map_sun, hard.rover_sun)
    diffs = [sun_azimuth_difference_deg(*case_suns(s, max_sun_azimuth_diff_deg=180.0)) for s in range(4)]
    nominal = [sun_azimuth_difference_deg(*case_suns(s)) for s in range(4)]
    assert diffs[0] == hard.sun_azimuth_difference_deg
    assert max(nominal) <= 30.0 and max(diffs) > 30.0
