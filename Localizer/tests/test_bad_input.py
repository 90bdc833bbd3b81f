"""Bad input gives a clear LocalizerError naming the problem, never a crash or a silent answer."""

import math

import numpy as np
import pytest

from Localizer import InputError, LocalizerError, OrbitalMap, Orthomosaic, SearchRegionError, match


@pytest.fixture(scope="module")
def small():
    rng = np.random.default_rng(3)
    app = rng.integers(0, 255, (400, 400)).astype(np.uint8)
    dem = rng.normal(size=(100, 100))
    m = OrbitalMap(app, dem, origin=(1000.0, 2000.0))
    o = Orthomosaic(app[150:250, 150:250].astype(float), dem[37:63, 37:63].copy())
    return m, o


@pytest.mark.parametrize("app,dem,msg", [
    (np.zeros((10, 10), bool), np.zeros((3, 3)), "dtype"),
    (np.zeros((10, 10), np.int32), np.zeros((3, 3)), "dtype"),
    (np.zeros((10, 10, 3), np.uint8), np.zeros((3, 3)), "2-D"),
    (np.zeros((40, 40), np.uint8), np.zeros((10, 10), np.int16), "dtype"),
    (np.zeros((40, 40), np.uint8), np.zeros((20, 10)), "extent"),
    ([[1, 2, 3]], np.zeros((3, 3)), "numpy array"),
])
def test_orbital_map_rejects_bad_arrays(app, dem, msg):
    with pytest.raises(InputError, match=msg):
        OrbitalMap(app, dem, origin=(0.0, 0.0))


def test_orbital_map_rejects_bad_origin_and_masks():
    a, d = np.zeros((40, 40), np.uint8), np.zeros((10, 10))
    with pytest.raises(InputError, match="origin"):
        OrbitalMap(a, d, origin=(math.nan, 0.0))
    with pytest.raises(InputError, match="appearance_valid"):
        OrbitalMap(a, d, origin=(0, 0), appearance_valid=np.ones((39, 40), bool))
    with pytest.raises(InputError, match="no valid pixel"):
        OrbitalMap(a, d, origin=(0, 0), appearance_valid=np.zeros((40, 40), bool))


def test_orthomosaic_rejects_bad_data():
    with pytest.raises(InputError, match="no valid data"):
        Orthomosaic(np.full((50, 50), np.nan), np.zeros((12, 12)))
    with pytest.raises(InputError, match="dtype"):
        Orthomosaic(np.zeros((50, 50), np.uint8), np.zeros((12, 12)))
    with pytest.raises(InputError, match="infinite"):
        a = np.zeros((50, 50))
        a[3, 3] = np.inf
        Orthomosaic(a, np.zeros((12, 12)))
    with pytest.raises(InputError, match="latitude"):
        Orthomosaic(np.zeros((50, 50)), np.zeros((12, 12)), latitude_deg=95.0)


@pytest.mark.parametrize("prior", [(math.nan, 2000.0), (1050.0, math.inf), (1050.0,), "here", None])
def test_bad_priors(small, prior):
    m, o = small
    with pytest.raises(InputError, match="prior"):
        match(m, o, prior=prior)


def test_search_disk_outside_map(small):
    m, o = small
    with pytest.raises(SearchRegionError, match="outside the map"):
        match(m, o, prior=(5000.0, 2000.0))


def test_search_disk_in_masked_area(small):
    m, o = small
    valid = np.zeros(m.shape, bool)
    valid[:, 300:] = True  # only the east edge has data; the disk around (1025, 1975) is masked
    holed = OrbitalMap(m.appearance, m.dem, origin=m.origin, appearance_valid=valid)
    with pytest.raises(SearchRegionError, match="masked"):
        match(holed, o, prior=(1025.0, 1950.0), search_radius_m=10.0)


def test_bad_options(small):
    m, o = small
    with pytest.raises(InputError, match="method"):
        match(m, o, prior=(1050.0, 1950.0), method="sift")
    with pytest.raises(InputError, match="option"):
        match(m, o, prior=(1050.0, 1950.0), dem_wieght=1.0)
    with pytest.raises(InputError, match="search_radius_m"):
        match(m, o, prior=(1050.0, 1950.0), search_radius_m=-3)
    with pytest.raises(InputError, match="weights"):
        match(m, o, prior=(1050.0, 1950.0), appearance_weight=0.0, dem_weight=0.0)
    with pytest.raises(InputError, match="OrbitalMap"):
        match("map.zip", o, prior=(1050.0, 1950.0))


def test_dem_method_without_dem(small):
    m, _ = small
    o = Orthomosaic(m.appearance[150:250, 150:250].astype(float), np.full((26, 26), np.nan))
    with pytest.raises(InputError, match="DEM"):
        match(m, o, prior=(1050.0, 1950.0), method="dem")
    r = match(m, o, prior=(1050.0, 1950.0))  # census simply runs without its DEM term
    assert not r.dem_used


def test_all_errors_are_value_errors():
    assert issubclass(LocalizerError, ValueError)
