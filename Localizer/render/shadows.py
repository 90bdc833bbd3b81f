"""Cast shadows on a heightfield for a distant sun, in O(cells).

The grid is turned so the direction towards the sun runs along +x. A cell at distance u along that axis is
lit when no cell nearer the sun rises above the sun line through it:
h(u') - u' tan(el) <= h(u) - u tan(el) for all u' > u, which is one reversed running maximum per row.
"""
from __future__ import annotations

import cv2
import numpy as np

from .terrain import Terrain

_FAR_BELOW = -1.0e6  # fills cells outside the DEM after rotation so they never cast a shadow


def sun_vector(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Unit vector towards the sun in ENU; azimuth clockwise from north."""
    a, e = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.array([np.cos(e) * np.sin(a), np.cos(e) * np.cos(a), np.sin(e)])


def lit_fraction(terrain: Terrain, azimuth_deg: float, elevation_deg: float,
                 softness_m: float | None = None) -> np.ndarray:
    """Fraction of the sun seen by each DEM cell (0 in shadow, 1 lit), float32, cached per sun.

    ``softness_m`` widens the shadow edge by how far the sun line passes below the occluder; the default of
    half a cell keeps edges from being one-cell staircases.
    """
    key = ("lit", round(azimuth_deg, 6), round(elevation_deg, 6), softness_m)
    if key in terrain._cache:
        return terrain._cache[key]
    if elevation_deg <= 0:
        return np.zeros(terrain.shape, np.float32)
    h, w = terrain.shape
    size = int(np.ceil(np.hypot(h, w))) + 4
    a = np.radians(azimuth_deg)
    toward = np.array([np.sin(a), -np.cos(a)])  # towards the sun in (column, row): rows run south
    perp = np.array([-toward[1], toward[0]])
    c_src = np.array([(w - 1) / 2.0, (h - 1) / 2.0])
    c_dst = (size - 1) / 2.0
    # Inverse map: source = c_src + (x - c) * toward + (y - c) * perp.
    M = np.array([[toward[0], perp[0], c_src[0] - c_dst * (toward[0] + perp[0])],
                  [toward[1], perp[1], c_src[1] - c_dst * (toward[1] + perp[1])]])
    rot = cv2.warpAffine(terrain.dem, M, (size, size), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=_FAR_BELOW)
    slope = np.float32(np.tan(np.radians(elevation_deg)) * terrain.res_m)
    g = rot - np.arange(size, dtype=np.float32)[None, :] * slope
    g[rot <= _FAR_BELOW / 2] = _FAR_BELOW
    # Highest sun-line intercept strictly nearer the sun than each cell.
    m = np.maximum.accumulate(g[:, ::-1], axis=1)[:, ::-1]
    ahead = np.full_like(m, _FAR_BELOW)
    ahead[:, :-1] = m[:, 1:]
    soft = np.float32(softness_m if softness_m is not None else 0.5 * terrain.res_m)
    lit_rot = np.clip(1.0 + (g - ahead) / soft, 0.0, 1.0).astype(np.float32)
    # Forward map back onto the DEM grid.
    lit = cv2.warpAffine(lit_rot, M, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                         borderValue=1.0)
    terrain._cache[key] = lit
    return lit
