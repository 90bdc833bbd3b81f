"""Lambertian shading with cast shadows of a heightfield under a distant sun.

Shared by the synthetic renderer and by the optional relighting of the map.
Sun azimuth is in degrees clockwise from north, elevation above the horizon;
grid rows run south and columns east.
"""

from __future__ import annotations

import math

import numpy as np


def sun_vector(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Unit vector towards the sun in (east, north, up)."""
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    return np.array([math.sin(az) * math.cos(el), math.cos(az) * math.cos(el), math.sin(el)])


def lambert(dem: np.ndarray, res_m: float, sun: tuple[float, float]) -> np.ndarray:
    """cos(incidence) clipped at 0, from central-difference surface normals."""
    dz_drow, dz_dcol = np.gradient(dem, res_m)
    gx, gy = dz_dcol, -dz_drow  # slopes east and north
    s = sun_vector(*sun)
    num = -gx * s[0] - gy * s[1] + s[2]
    return np.maximum(num / np.sqrt(1.0 + gx * gx + gy * gy), 0.0)


def cast_shadow(dem: np.ndarray, res_m: float, sun: tuple[float, float], max_dist_m: float = 40.0
                ) -> np.ndarray:
    """True where the terrain between a cell and the sun rises above the ray to the sun.

    Marches towards the sun one cell at a time with whole-cell shifts (fast
    slicing); the distance is bounded by the relief over tan(elevation).
    """
    az, el = math.radians(sun[0]), math.radians(sun[1])
    relief = float(np.nanmax(dem) - np.nanmin(dem))
    dist = min(max_dist_m, relief / max(math.tan(el), 1e-3))
    steps = int(dist / res_m)
    shadow = np.zeros(dem.shape, bool)
    h, w = dem.shape
    de, dn = math.sin(az), math.cos(az)
    rise = math.tan(el) * res_m
    for t in range(1, steps + 1):
        dr, dc = int(round(-dn * t)), int(round(de * t))
        if abs(dr) >= h or abs(dc) >= w:
            break
        # cell (r, c) looks at (r + dr, c + dc)
        src = dem[max(dr, 0):h + min(dr, 0), max(dc, 0):w + min(dc, 0)]
        dst = (slice(max(-dr, 0), h + min(-dr, 0)), slice(max(-dc, 0), w + min(-dc, 0)))
        shadow[dst] |= src > dem[dst] + rise * math.hypot(dr, dc)
    return shadow


def shade(dem: np.ndarray, res_m: float, sun: tuple[float, float], ambient: float = 0.2,
          shadows: bool = True) -> np.ndarray:
    """Relative irradiance: ambient sky light plus direct Lambertian light where not shadowed."""
    direct = lambert(dem, res_m, sun)
    if shadows:
        direct = np.where(cast_shadow(dem, res_m, sun), 0.0, direct)
    return ambient + (1.0 - ambient) * direct
