import cv2
import numpy as np
import pytest

from Localizer.stereo import point_cloud_from_panorama
from Localizer.stereo.pipeline import PipelineOptions, _rectifier
from Localizer.stereo.reproject import rectified_points

from .scenes import flat_panorama


@pytest.fixture(scope="module")
def flat():
    return flat_panorama(width=320, wedges=[(0.0, -25.0), (144.0, -25.0)], seed=3)


def test_flat_ground_reprojects_to_height_zero(flat):
    pano, truth = flat
    cloud = point_cloud_from_panorama(pano)
    z0 = truth["rover_ground_enz"][2]
    r = cloud.range_m
    near = r < 8.0
    assert near.sum() > 5000
    dz = cloud.xyz[near, 2] - z0
    assert abs(np.median(dz)) < 0.03
    assert np.sqrt(np.mean(dz ** 2)) < 0.08
    far = (r > 10.0) & (r < 20.0)
    assert np.median(np.abs(cloud.xyz[far, 2] - z0)) < 0.15
    # both wedges contribute, in their own directions
    assert set(np.unique(cloud.wedge)) == {0, 1}


def test_points_lie_where_the_wedges_look(flat):
    pano, _ = flat
    cloud = point_cloud_from_panorama(pano)
    heading = pano.attitude.heading_deg
    r_sr = pano.attitude.site_from_rover()
    for i, w in enumerate(pano.wedges):
        (_, c_l), _ = pano.rig.camera_poses_in_rover(w.pan_deg, w.tilt_deg)
        xyz = cloud.xyz[cloud.wedge == i] - r_sr @ c_l  # seen from the camera, not the rover centre
        az = np.degrees(np.arctan2(xyz[:, 0], xyz[:, 1]))
        centre = (heading + w.pan_deg) % 360.0
        diff = (az - centre + 180.0) % 360.0 - 180.0
        assert abs(np.median(diff)) < 25.0  # the rover body hides part of the rearward wedge
        assert np.percentile(np.abs(diff), 99) < 55.0  # inside the 96 degree field of view


def test_rectified_points_match_opencv_reproject(flat):
    pano, _ = flat
    rect = _rectifier(pano, PipelineOptions().rectify_alpha)
    rng = np.random.default_rng(0)
    disp = rng.uniform(5, 60, (rect.size[1], rect.size[0])).astype(np.float32)
    disp[rng.random(disp.shape) < 0.5] = np.nan
    pts, pix = rectified_points(disp, rect.Q)
    ref = cv2.reprojectImageTo3D(np.nan_to_num(disp, nan=1.0), rect.Q)
    np.testing.assert_allclose(pts, ref[pix[:, 0], pix[:, 1]], rtol=1e-4, atol=1e-4)
