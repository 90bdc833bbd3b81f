"""Map preparation: route mask, DEM quantisation, reduction, GeoTIFF input, CLI."""

import numpy as np
import pytest
import tifffile

from Localizer import InputError
from Localizer.mappackage import load_map_package
from Localizer.mapprep import main, prepare_map, route_mask
from Localizer.synthetic import make_world, render_orbital


def test_route_mask_matches_exact_distance():
    rng = np.random.default_rng(0)
    origin, res = (1000.0, 5000.0), 0.25
    shape = (480, 600)
    route = np.array([[1010.0, 4990.0], [1100.0, 4930.0], [1140.0, 4960.0]]) + rng.normal(0, 1, (3, 2))
    mask = route_mask(shape, origin, res, route, 20.0)
    yy, xx = np.mgrid[0:shape[0], 0:shape[1]]
    px, py = origin[0] + (xx + 0.5) * res, origin[1] - (yy + 0.5) * res
    d = np.full(shape, np.inf)
    for a, b in zip(route[:-1], route[1:]):
        ab = b - a
        t = np.clip(((px - a[0]) * ab[0] + (py - a[1]) * ab[1]) / (ab @ ab), 0, 1)
        d = np.minimum(d, np.hypot(px - a[0] - t * ab[0], py - a[1] - t * ab[1]))
    assert np.array_equal(mask, d <= 20.0)


def test_prepare_map_masks_quantises_and_reduces():
    world = make_world("plains", 2, size_m=96.0, res_m=0.25)
    orbital = render_orbital(world, seed=2)
    e0, n0 = orbital.origin
    route = np.array([[e0 + 10, n0 - 10], [e0 + 40, n0 - 50]])
    prep = prepare_map(orbital, route, mask_radius_m=20.0, reduce_to_m=0.5)
    assert prep.appearance_res_m == 0.5 and prep.appearance.dtype == np.uint8
    assert prep.appearance.shape == (orbital.shape[0] // 2, orbital.shape[1] // 2)
    assert 0.05 < prep.appearance_valid.mean() < 0.6
    assert not prep.appearance_valid[-1, -1] and prep.appearance_valid[20, 20]
    z = prep.dem[prep.dem_valid]
    steps = (z - z.min()) / 0.01
    assert np.allclose(steps, np.rint(steps), atol=1e-6)
    with pytest.raises(InputError, match="route"):
        prepare_map(orbital, np.array([[0.0, 0.0]]), mask_radius_m=20.0)


def test_cli_on_geotiff(tmp_path, capsys):
    world = make_world("rocky", 4, size_m=96.0, res_m=0.25)
    orbital = render_orbital(world, seed=4)
    e0, n0 = orbital.origin

    def geotiff(path, data, res):
        tags = [(33550, "d", 3, (res, res, 0.0), False),
                (33922, "d", 6, (0.0, 0.0, 0.0, e0, n0, 0.0), False)]
        tifffile.imwrite(path, data, extratags=tags)

    geotiff(tmp_path / "app.tif", orbital.appearance, 0.25)
    geotiff(tmp_path / "dem.tif", orbital.dem.astype(np.float32), 1.0)
    (tmp_path / "route.csv").write_text(f"easting,northing\n{e0 + 20},{n0 - 20}\n{e0 + 70},{n0 - 60}\n")
    out = tmp_path / "map.lmap"
    rc = main(["--appearance", str(tmp_path / "app.tif"), "--dem", str(tmp_path / "dem.tif"),
               "--route", str(tmp_path / "route.csv"), "--out", str(out), "--mask-radius", "25"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "bytes" in text and "PNG" in text
    m = load_map_package(out)
    assert m.origin == (e0, n0) and m.appearance_res_m == 0.25
    assert np.array_equal(m.appearance[m.appearance_valid], orbital.appearance[m.appearance_valid])
    rc = main(["--appearance", str(tmp_path / "missing.tif"), "--dem", str(tmp_path / "dem.tif"),
               "--route", str(tmp_path / "route.csv"), "--out", str(out)])
    assert rc == 2 and "not found" in capsys.readouterr().err
