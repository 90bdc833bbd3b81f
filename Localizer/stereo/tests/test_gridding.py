import numpy as np
import pytest

from Localizer.stereo.gridding import cell_centres, mean_grid, median_grid, ring_coverage
from Localizer.stereo.pipeline import PipelineOptions, PointCloud, grids_from_points


def test_cells_are_north_up_with_the_rover_at_the_centre():
    # a point 1.1 m east and 2.6 m north of the rover
    g, c = mean_grid(np.array([1.1]), np.array([2.6]), np.array([7.0]), radius_m=5.0, res_m=0.25)
    assert g.shape == (40, 40)
    row, col = np.argwhere(np.isfinite(g))[0]
    assert (row, col) == (20 - 11, 20 + 4)  # rows run south from the top-left corner
    assert g[row, col] == 7.0 and c.sum() == 1
    e, n = cell_centres(40, 0.25)
    assert e[row, col] == pytest.approx(1.125) and n[row, col] == pytest.approx(2.625)


def test_missing_cells_stay_missing_and_means_are_weighted():
    e = np.array([0.1, 0.2, 3.1])
    n = np.array([0.1, 0.2, 3.1])
    v = np.array([1.0, 3.0, 5.0])
    g, _ = mean_grid(e, n, v, radius_m=4.0, res_m=1.0, weights=np.array([1.0, 3.0, 1.0]))
    assert np.isfinite(g).sum() == 2
    assert g[3, 4] == pytest.approx(2.5)
    assert np.isnan(g[0, 0])


def test_median_grid_resists_outliers_and_min_count():
    e = np.full(5, 0.5)
    n = np.full(5, 0.5)
    z = np.array([0.1, 0.12, 0.11, 9.0, 0.09])
    g, _ = median_grid(e, n, z, radius_m=2.0, res_m=1.0, min_count=3)
    assert g[1, 2] == pytest.approx(0.11)
    g, _ = median_grid(e[:2], n[:2], z[:2], radius_m=2.0, res_m=1.0, min_count=3)
    assert np.isnan(g).all()


def test_grids_from_points_shapes_and_coverage():
    rng = np.random.default_rng(1)
    r = rng.uniform(1.5, 10.0, 20000)
    a = rng.uniform(0, 2 * np.pi, 20000)
    xyz = np.stack([r * np.sin(a), r * np.cos(a), 0.05 * r], axis=1)
    cloud = PointCloud(xyz, rng.random(20000).astype(np.float32), np.zeros(20000, np.int16))
    app, dem = grids_from_points(cloud, PipelineOptions(grid_radius_m=20.0))
    assert app.shape == (160, 160) and dem.shape == (40, 40)
    cov = ring_coverage(np.isfinite(app), 0.25, [(2.0, 5.0), (12.0, 20.0)])
    assert cov["2-5"] > 0.95 and cov["12-20"] == 0.0
    e, n = cell_centres(40, 1.0)
    rr = np.hypot(e, n)
    sel = np.isfinite(dem)
    np.testing.assert_allclose(dem[sel], 0.05 * rr[sel], atol=0.04)
