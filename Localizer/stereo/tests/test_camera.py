import json

import numpy as np
import pytest

from Localizer.stereo import Attitude, StereoRig, navcam_rig
from Localizer.stereo.camera import navcam_intrinsics


def test_navcam_field_of_view_and_roundtrip_of_rays():
    cam = navcam_intrinsics(640, 480)
    rays = cam.pixel_rays()
    h_half = np.degrees(np.arctan2(rays[240, -1, 0], rays[240, -1, 2]))
    v_half = np.degrees(np.arctan2(rays[-1, 320, 1], rays[-1, 320, 2]))
    assert 2 * h_half == pytest.approx(96.0, abs=1.0)
    assert 2 * v_half == pytest.approx(73.0, abs=1.0)
    uv = cam.project(rays.reshape(-1, 3)[::97])
    u, v = np.meshgrid(np.arange(640.0), np.arange(480.0))
    expect = np.stack([u.ravel(), v.ravel()], axis=1)[::97]
    assert np.abs(uv - expect).max() < 1e-3


def test_rig_json_roundtrip(tmp_path):
    rig = navcam_rig(320, 240, toe_in_deg=0.3)
    rig.save(tmp_path / "cam.json")
    back = StereoRig.load(tmp_path / "cam.json")
    assert json.loads((tmp_path / "cam.json").read_text())["format"] == "navcam-stereo/1"
    np.testing.assert_allclose(back.R, rig.R, atol=1e-12)
    np.testing.assert_allclose(back.T, rig.T)
    assert back.left.distortion == pytest.approx(rig.left.distortion)
    assert back.baseline_m == pytest.approx(0.424)


def test_camera_poses_follow_pan_and_baseline():
    rig = navcam_rig(320, 240)
    (r_l, c_l), (r_r, c_r) = rig.camera_poses_in_rover(pan_deg=90.0, tilt_deg=0.0)
    # pan 90 deg (clockwise from forward) looks to the rover's right, i.e. -y in the rover frame
    np.testing.assert_allclose(r_l[:, 2], [0, -1, 0], atol=1e-12)
    assert np.linalg.norm(c_r - c_l) == pytest.approx(0.424)
    # the right camera sits to the right of the left one as seen along the optical axis
    assert (c_r - c_l) @ r_l[:, 0] == pytest.approx(0.424)
    assert c_l[2] == pytest.approx(1.9)


def test_attitude_heading_east_points_forward_east():
    r = Attitude(heading_deg=90.0).site_from_rover()
    np.testing.assert_allclose(r @ [1, 0, 0], [1, 0, 0], atol=1e-12)
    r = Attitude(heading_deg=0.0, pitch_deg=10.0).site_from_rover()
    assert (r @ [1, 0, 0])[2] == pytest.approx(np.sin(np.radians(10.0)))
    r = Attitude(heading_deg=0.0, roll_deg=10.0).site_from_rover()
    assert (r @ [0, 1, 0])[2] == pytest.approx(np.sin(np.radians(10.0)))  # left side up


def test_bad_camera_model_is_named():
    with pytest.raises(ValueError, match="format"):
        StereoRig.from_json({"format": "nope"})
    d = navcam_rig(64, 48).to_json()
    del d["left"]
    with pytest.raises(ValueError, match="left"):
        StereoRig.from_json(d)
