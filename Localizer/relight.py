"""Re-shade a map window for the rover's sun using the map DEM.

The orbital image is roughly albedo x shading(map sun).  Dividing by the
shading predicted from the 1 m DEM and multiplying by the shading for the
rover's sun moves the large-scale shading and shadows to where the rover
saw them.  Shading finer than the DEM (small rocks) cannot be moved.
"""

from __future__ import annotations

import numpy as np

from .errors import InputError
from .gridinterp import bilinear_grid
from .model import OrbitalMap
from .shading import shade


def relight_region(orbital: OrbitalMap, region: np.ndarray, valid: np.ndarray, row0: int, col0: int,
                   rover_sun: tuple[float, float] | None) -> np.ndarray:
    """``region`` (appearance window starting at map pixel (row0, col0)) relit for ``rover_sun``."""
    if orbital.sun is None or rover_sun is None:
        raise InputError("relight needs the map's sun (OrbitalMap.sun) and the rover's (Orthomosaic.sun)")
    res, dres = orbital.appearance_res_m, orbital.dem_res_m
    h, w = region.shape
    rows = (row0 + np.arange(h) + 0.5) * res / dres - 0.5
    cols = (col0 + np.arange(w) + 0.5) * res / dres - 0.5
    dem = np.where(orbital.dem_valid, orbital.dem, np.nan)
    fill = float(np.nanmean(dem)) if np.isfinite(dem).any() else 0.0
    dem = np.where(np.isfinite(dem), dem, fill)
    z = bilinear_grid(dem, rows, cols, mode="nearest")
    s_map = shade(z, res, orbital.sun)
    s_rov = shade(z, res, rover_sun)
    return np.where(valid, region * s_rov / np.maximum(s_map, 0.05), 0.0)
