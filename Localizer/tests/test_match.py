"""End-to-end matching on synthetic cases, holes, easting scale and baselines."""

import math

import numpy as np
import pytest

from Localizer import MatchResult, OrbitalMap, Orthomosaic, match
from Localizer.synthetic import make_world, render_orbital, render_rover
from Localizer.subpixel import quadratic_peak


def err(result, case):
    return math.hypot(result.easting - case.truth[0], result.northing - case.truth[1])


def test_census_localizes_rocky_case(rocky_case):
    r = match(rocky_case.orbital, rocky_case.ortho, prior=rocky_case.prior)
    assert isinstance(r, MatchResult)
    assert err(r, rocky_case) < 0.3
    assert not r.ambiguous
    assert r.uncertainty_m >= err(r, rocky_case)
    assert r.offset == pytest.approx((r.easting - rocky_case.prior[0], r.northing - rocky_case.prior[1]))
    assert r.surface.shape == (241, 241)
    assert np.isnan(r.surface[0, 0])  # outside the disk
    assert r.dem_used and r.elapsed_s > 0


@pytest.mark.parametrize("method", ["ncc", "mi", "dem"])
def test_baselines_share_the_api(rocky_case, method):
    r = match(rocky_case.orbital, rocky_case.ortho, prior=rocky_case.prior, method=method)
    assert r.method == method
    assert err(r, rocky_case) < (1.5 if method == "dem" else 0.5)


def test_prior_far_inside_radius_100(rocky_case):
    """A 100 m search from the same prior: the map is smaller than the disk, which is fine."""
    r = match(rocky_case.orbital, rocky_case.ortho, prior=rocky_case.prior, search_radius_m=100.0)
    assert err(r, rocky_case) < 0.3


def test_map_with_holes_far_from_route(rocky_case):
    """Masking a band of the map away from the truth must not move the answer."""
    m = rocky_case.orbital
    valid = m.appearance_valid.copy()
    valid[:60, :] = False
    valid[:, -50:] = False
    dem_valid = m.dem_valid.copy()
    dem_valid[:15, :] = False
    holed = OrbitalMap(m.appearance, m.dem, origin=m.origin, appearance_valid=valid, dem_valid=dem_valid,
                       sun=m.sun)
    r0 = match(m, rocky_case.ortho, prior=rocky_case.prior)
    r1 = match(holed, rocky_case.ortho, prior=rocky_case.prior)
    assert err(r1, rocky_case) < 0.3
    assert abs(r1.easting - r0.easting) < 0.1 and abs(r1.northing - r0.northing) < 0.1


def test_easting_scale_correction_needed_and_applied():
    """At 45 deg latitude the map easting is stretched by 34 %: without the
    correction the template no longer fits; with it the match is accurate."""
    world = make_world("rocky", 5, size_m=120.0, latitude_deg=45.0)
    orbital = render_orbital(world, sun=(250.0, 45.0), seed=5)
    e_min, e_max, n_min, n_max = orbital.bounds()
    truth = ((e_min + e_max) / 2, (n_min + n_max) / 2)
    ortho = render_rover(world, truth, sun=(255.0, 45.0), seed=5)
    prior = (truth[0] + 6.0, truth[1] - 4.0)
    good = match(orbital, ortho, prior=prior, search_radius_m=12.0)
    assert good.easting_scale == pytest.approx(math.cos(math.radians(18.4663)) / math.cos(math.radians(45.0)))
    assert math.hypot(good.easting - truth[0], good.northing - truth[1]) < 0.3
    blind = Orthomosaic(ortho.appearance, ortho.dem, latitude_deg=None)
    bad = match(orbital, blind, prior=prior, search_radius_m=12.0)
    assert bad.best_score > good.best_score + 0.05


def test_subpixel_quadratic_recovers_known_minimum():
    yy, xx = np.mgrid[-5:6, -5:6].astype(float)
    s = 2.0 * (xx - 0.3) ** 2 + 1.0 * (yy + 0.2) ** 2 + 0.5 * (xx - 0.3) * (yy + 0.2)
    dy, dx, hess = quadratic_peak(s, 5, 5)
    assert (dy, dx) == pytest.approx((-0.2, 0.3), abs=1e-9)
    assert hess is not None


def test_half_resolution_map(rocky_case):
    """A map reduced to 0.5 m still localizes a 0.25 m orthomosaic."""
    m = rocky_case.orbital
    a = m.appearance.astype(float)
    h, w = (a.shape[0] // 2) * 2, (a.shape[1] // 2) * 2
    half = a[:h, :w].reshape(h // 2, 2, w // 2, 2).mean(axis=(1, 3))
    dem = m.dem[: int(math.ceil(h * 0.25)), : int(math.ceil(w * 0.25))]
    m2 = OrbitalMap(half, dem, origin=m.origin, appearance_res_m=0.5)
    r = match(m2, rocky_case.ortho, prior=rocky_case.prior)
    assert err(r, rocky_case) < 0.5
    assert r.surface_res_m == 0.5


def test_separable_bilinear_equals_scipy():
    from scipy import ndimage
    from Localizer.matcher import _bilinear_on_grid
    a = np.random.default_rng(0).normal(size=(30, 40))
    r, c = np.linspace(1.2, 27.9, 50), np.linspace(0.5, 38.3, 60)
    rr, cc = np.meshgrid(r, c, indexing="ij")
    assert np.allclose(_bilinear_on_grid(a, r, c), ndimage.map_coordinates(a, [rr, cc], order=1), atol=1e-12)
