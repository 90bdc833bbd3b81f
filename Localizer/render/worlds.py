"""Glue between the core's synthetic worlds (``Localizer.synthetic``) and the NavCam renderer.

A World is in true metres (x east, y south from its top-left corner) with a map origin; the map easting of a
point is origin_e + k * x, k = cos(phi0) / cos(phi). The renderer works in a local true-metre frame
(e = x, n = -y), so the panorama and the orthomosaic built from it are in true metres, as on the rover.
"""
from __future__ import annotations

from ..geometry import JEZERO_LATITUDE_TRUE_SCALE_DEG, easting_scale
from .terrain import Terrain


def terrain_from_world(world) -> Terrain:
    """The world's (rover-visible) surface as a Terrain in the local true-metre frame."""
    return Terrain(world.dem, world.albedo, world.res_m, origin=(0.0, 0.0))


def local_position(world, easting: float, northing: float,
                   latitude_true_scale_deg: float = JEZERO_LATITUDE_TRUE_SCALE_DEG) -> tuple[float, float]:
    """Local (e, n) true metres of a map position."""
    k = easting_scale(world.latitude_deg, latitude_true_scale_deg)
    return (easting - world.origin[0]) / k, northing - world.origin[1]
