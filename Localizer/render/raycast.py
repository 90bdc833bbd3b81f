"""First-hit ray casting of a heightfield on a spherical (azimuth x elevation) grid around one camera centre.

Every ray of one azimuth lies in the same vertical half-plane, so one terrain profile per azimuth serves all
elevations: the ray at elevation el first meets the terrain at the first profile sample whose running
maximum of elevation angle reaches el. That is one sorted search for the whole grid (the column index is
added to the running maxima to make the flattened array monotonic), then a linear refinement between the
two straddling samples. This is the "voxel space" idea, exact up to the profile sampling.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .terrain import Terrain, sample


@dataclass
class SphericalHits:
    azimuth: np.ndarray    # (n_az,) radians, clockwise from north
    elevation: np.ndarray  # (n_el,) radians, descending (row 0 is the top)
    dist_h: np.ndarray     # (n_el, n_az) horizontal distance to the hit, inf for no hit (sky)
    e: np.ndarray          # (n_el, n_az) hit easting, northing, height (NaN for sky)
    n: np.ndarray
    z: np.ndarray


def profile_distances(d_min: float, d_max: float, near_step: float, angular_step: float) -> np.ndarray:
    """Sample distances: fixed ``near_step`` close in, then growing with distance like a pixel footprint."""
    out = [d_min]
    d = d_min
    while d < d_max:
        d += max(near_step, d * angular_step)
        out.append(d)
    return np.asarray(out, dtype=np.float64)


def cast(terrain: Terrain, centre: np.ndarray, azimuth: np.ndarray, elevation: np.ndarray, *,
         d_min: float = 0.3, d_max: float = 80.0, angular_step: float | None = None) -> SphericalHits:
    """Cast all (elevation, azimuth) rays from ``centre`` (e, n, z) against the terrain."""
    az = np.asarray(azimuth, dtype=np.float64)
    el = np.asarray(elevation, dtype=np.float64)
    if angular_step is None:
        angular_step = float(np.abs(np.diff(el)).min()) if el.size > 1 else 0.002
    # Near samples at half a DEM cell keep the bilinear profile exact; far ones follow the pixel footprint.
    d = profile_distances(d_min, d_max, 0.5 * terrain.res_m, angular_step)
    ce, cn, cz = map(float, centre)
    pe = ce + np.sin(az)[:, None] * d[None, :]
    pn = cn + np.cos(az)[:, None] * d[None, :]
    u, v = terrain.to_pixel(pe, pn)
    h = sample(terrain.dem, u, v).astype(np.float64)  # (n_az, n_d)
    # Outside the DEM nothing is hit: those samples are pushed far below the ray.
    hh, ww = terrain.shape
    outside = (u < -0.5) | (v < -0.5) | (u > ww - 0.5) | (v > hh - 0.5)
    h[outside] = -1.0e4
    phi = np.arctan2(h - cz, d[None, :])
    run = np.maximum.accumulate(phi, axis=1)
    n_az, n_d = run.shape
    offset = 10.0  # > the range of any angle in radians, so columns never interleave
    keys = (run + offset * np.arange(n_az)[:, None]).ravel()
    queries = el[None, :] + offset * np.arange(n_az)[:, None]  # (n_az, n_el)
    k = np.searchsorted(keys, queries.ravel(), side="left").reshape(n_az, el.size) - n_d * np.arange(n_az)[:, None]
    hit = k < n_d
    kc = np.clip(k, 1, n_d - 1)
    rows = np.arange(n_az)[:, None]
    tan_el = np.tan(el)[None, :]
    d0, d1 = d[kc - 1], d[kc]
    f0 = h[rows, kc - 1] - (cz + d0 * tan_el)
    f1 = h[rows, kc] - (cz + d1 * tan_el)
    denom = f0 - f1
    t = np.where(np.abs(denom) > 1e-12, f0 / np.where(denom == 0, 1, denom), 0.0)
    dist = d0 + np.clip(t, 0.0, 1.0) * (d1 - d0)
    dist = np.where(k == 0, d[0], dist)
    dist = np.where(hit, dist, np.inf).T  # (n_el, n_az)
    sa, ca = np.sin(az)[None, :], np.cos(az)[None, :]
    with np.errstate(invalid="ignore"):
        e = np.where(np.isfinite(dist), ce + dist * sa, np.nan)
        n = np.where(np.isfinite(dist), cn + dist * ca, np.nan)
        z = np.where(np.isfinite(dist), cz + dist * np.tan(el)[:, None], np.nan)
    return SphericalHits(az, el, dist, e, n, z)
