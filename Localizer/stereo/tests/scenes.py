"""Small known scenes for the stereo tests (seeded)."""
from __future__ import annotations

import numpy as np

from Localizer.render import Scene, Sun, Terrain, render_panorama
from Localizer.stereo import navcam_rig


def flat_ground(size_m: float = 60.0, res_m: float = 0.05, seed: int = 0) -> Terrain:
    """A level plane at height 0 with a random albedo texture."""
    import cv2
    rng = np.random.default_rng(seed)
    n = int(size_m / res_m)
    alb = 0.25 + 0.08 * cv2.GaussianBlur(rng.standard_normal((n, n)).astype(np.float32), (0, 0), 2.0) / 0.14
    return Terrain(np.zeros((n, n), np.float32), np.clip(alb, 0.05, 0.6), res_m, (-size_m / 2, size_m / 2))


def flat_panorama(width: int = 320, wedges=None, seed: int = 0, heading_deg: float = 20.0):
    rig = navcam_rig(width, width * 3 // 4)
    scene = Scene(flat_ground(seed=seed), Sun(230.0, 40.0))
    return render_panorama(scene, rig, 0.0, 0.0, heading_deg, wedges, seed=seed)
