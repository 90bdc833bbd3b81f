import numpy as np
import pytest

from Localizer.render import Scene, SensorModel, Sun, Terrain, expose, flat_images, render_panorama, render_view
from Localizer.render.navcam import camera_centre_rotation
from Localizer.render.raycast import cast
from Localizer.render.shadows import lit_fraction
from Localizer.stereo import Attitude, navcam_rig
from Localizer.stereo.camera import navcam_intrinsics


def _plane(size_m=40.0, res_m=0.1, height=0.0):
    n = int(size_m / res_m)
    rng = np.random.default_rng(0)
    return Terrain(np.full((n, n), height, np.float32), (0.2 + 0.1 * rng.random((n, n))).astype(np.float32),
                   res_m, (-size_m / 2, size_m / 2))


def test_raycast_hits_a_plane_at_the_right_distance_and_misses_above_the_horizon():
    t = _plane(60.0)  # the -5 degree ray lands 22.9 m out
    el = np.radians([30.0, 5.0, -5.0, -20.0, -60.0])
    hits = cast(t, np.array([0.0, 0.0, 2.0]), np.radians([0.0, 90.0, 200.0]), el, d_max=60.0)
    expect = 2.0 / np.tan(-el[2:])
    for j in range(3):
        assert np.isinf(hits.dist_h[:2, j]).all()
        np.testing.assert_allclose(hits.dist_h[2:, j], expect, rtol=2e-3)
        np.testing.assert_allclose(hits.z[2:, j], 0.0, atol=2e-3)


def test_raycast_sees_a_wall_before_the_ground_behind_it():
    t = _plane()
    rows = slice(None, 100)  # northern part: a 3 m wall at northing >= 10 m
    t.dem[rows] = 3.0
    hits = cast(t, np.array([0.0, 0.0, 2.0]), np.array([0.0]), np.radians([1.0, -2.0]), angular_step=0.002)
    assert hits.dist_h[0, 0] == pytest.approx(10.0, abs=0.1)
    assert hits.z[0, 0] > 2.0


def test_cast_shadow_of_a_pillar_points_away_from_the_sun():
    t = _plane(20.0, 0.05)
    c = t.dem.shape[0] // 2
    t.dem[c - 2:c + 3, c - 2:c + 3] = 1.0  # 25 cm pillar, 1 m tall, at the centre
    lit = lit_fraction(t, azimuth_deg=90.0, elevation_deg=45.0)  # sun in the east
    west = lit[c, c - 25:c - 5]  # 0.25..1.25 m to the west: shadow ~1 m long
    east = lit[c, c + 5:c + 25]
    assert west[-10:].mean() < 0.1 and east.mean() > 0.99
    assert lit[c, c - 30:c - 26].mean() > 0.9  # beyond the 1 m shadow


def test_vignetting_exposure_and_noise_are_seeded():
    cam = navcam_intrinsics(160, 120)
    s = SensorModel()
    a = flat_images(cam, s, 1, seed=4)[0].astype(float)
    b = flat_images(cam, s, 1, seed=4)[0].astype(float)
    c = flat_images(cam, s, 1, seed=5)[0].astype(float)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert a[:10, :10].mean() < 0.5 * a[55:65, 75:85].mean()  # radial falloff
    dn, exp = expose(np.full((120, 160), 0.3, np.float32), cam, s, np.random.default_rng(0))
    dn2, exp2 = expose(np.full((120, 160), 0.6, np.float32), cam, s, np.random.default_rng(0))
    assert exp2 == pytest.approx(exp / 2, rel=1e-3)  # auto-exposure halves for a twice brighter scene
    assert dn.max() <= 4095 and dn.dtype == np.uint16


def test_view_has_sky_on_top_ground_below_and_the_rover_body_when_looking_back():
    t = _plane()
    rig = navcam_rig(160, 120)
    scene = Scene(t, Sun(200.0, 40.0))
    att = Attitude(0.0)
    ground = np.array([0.0, 0.0, 0.0])
    (r_l, c_l), _ = rig.camera_poses_in_rover(180.0, -35.0)
    centre, r_sc = camera_centre_rotation(ground, att, r_l, c_l)
    v = render_view(scene, rig.left, r_sc, centre, ground, att)
    assert np.isinf(v.range_m[0]).all()            # sky
    assert np.isfinite(v.range_m[-1]).all()         # ground or body
    assert v.body.mean() > 0.05                     # deck and RTG behind the mast
    (r_l, c_l), _ = rig.camera_poses_in_rover(0.0, 0.0)
    centre, r_sc = camera_centre_rotation(ground, att, r_l, c_l)
    v = render_view(scene, rig.left, r_sc, centre, ground, att)
    assert v.body.mean() < 0.02


def test_panorama_is_deterministic_and_roundtrips(tmp_path):
    t = _plane(30.0, 0.1)
    rig = navcam_rig(96, 72)
    scene = Scene(t, Sun(250.0, 30.0))
    p1, truth = render_panorama(scene, rig, 0.5, -0.5, 10.0, [(0, -20), (120, -20), (240, -20)], seed=9)
    p2, _ = render_panorama(scene, rig, 0.5, -0.5, 10.0, [(0, -20), (120, -20), (240, -20)], seed=9)
    assert all(np.array_equal(a.left, b.left) for a, b in zip(p1.wedges, p2.wedges))
    assert truth["rover_ground_enz"][:2] == [0.5, -0.5]
    from Localizer.stereo import Panorama
    path = p1.save(tmp_path / "p")
    back = Panorama.load(path)
    assert len(back.wedges) == 3 and back.wedges[1].pan_deg == 120
    assert np.array_equal(back.wedges[2].right, p1.wedges[2].right)
    assert back.wedges[0].exposure_left_s == p1.wedges[0].exposure_left_s
    assert back.attitude == p1.attitude
