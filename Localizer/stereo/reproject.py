"""Disparity -> 3-D points in the rectified left camera -> rover frame -> site frame (ENU at the rover)."""
from __future__ import annotations

import numpy as np

from .disparity import Rectifier


def rectified_points(disp: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) points in the rectified left camera frame for the finite disparities, and their pixel indices.

    The same homogeneous product as cv2.reprojectImageTo3D, but only over valid pixels (a panorama is
    mostly masked far field and sky, so this does a fraction of the work).
    """
    v, u = np.nonzero(np.isfinite(disp))
    d = disp[v, u].astype(np.float64)
    hom = np.stack([u, v, d, np.ones_like(d)], axis=0).astype(np.float64)
    X = Q @ hom
    pts = (X[:3] / X[3]).T
    return pts, np.stack([v, u], axis=1)


def site_transform(rectifier: Rectifier, r_rover_cam: np.ndarray, c_rover: np.ndarray,
                   r_site_rover: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) taking rectified-left-camera points to the site frame: x_site = R x_rect + t."""
    r_cam_rect = rectifier.R1.T  # R1 turns the raw left camera frame into the rectified one
    R = r_site_rover @ r_rover_cam @ r_cam_rect
    t = r_site_rover @ c_rover
    return R, t


def to_site(pts_rect: np.ndarray, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    return pts_rect @ R.T + t
