"""Synthetic Mars-like terrain ("worlds"), deterministic from a seed.

A world is a fine heightfield plus albedo on a regular grid in true metres
(rows south, columns east) with the map coordinates of its top-left corner.
Kinds:

rocky   rolling relief, a power-law population of rocks, bedrock patches
plains  low, smooth relief with weak albedo variation and few rocks
        (feature-poor)
dunes   periodic asymmetric ridges with little else (repetitive)
tracks  moderately rocky terrain crossed by fresh rover wheel tracks that are
        not in the orbital image (``dem_orbital``/``albedo_orbital`` hold the
        terrain as the orbiter saw it)
ripples a megaripple field on low relief: sinuous crests 3-6 m apart,
        0.1-0.3 m high, brighter coarse-grained crests (repetitive texture that
        the 1 m DTM only partly resolves)

``LEGACY_KINDS`` are the four of the original benchmark (its cases are unchanged).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy import ndimage

LEGACY_KINDS = ("rocky", "plains", "dunes", "tracks")
KINDS = LEGACY_KINDS + ("ripples",)

# Map coordinates of the Jezero Crater area in the Jezero equidistant
# cylindrical projection, so tests exercise realistic (large) coordinates.
JEZERO_EASTING_M = 4_354_000.0
JEZERO_NORTHING_M = 1_093_000.0
JEZERO_LATITUDE_DEG = 18.44


@dataclasses.dataclass
class World:
    """A terrain patch.  ``dem`` and ``albedo`` are float32 (rows south, columns east)."""

    kind: str
    seed: int
    dem: np.ndarray
    albedo: np.ndarray
    res_m: float
    origin: tuple[float, float]
    latitude_deg: float = JEZERO_LATITUDE_DEG
    dem_orbital: np.ndarray | None = None
    albedo_orbital: np.ndarray | None = None
    track_path: np.ndarray | None = None  # (n, 2) true metres (x east, y south) from the corner

    @property
    def size_m(self) -> tuple[float, float]:
        return (self.dem.shape[0] * self.res_m, self.dem.shape[1] * self.res_m)

    def orbital_surface(self) -> tuple[np.ndarray, np.ndarray]:
        """(dem, albedo) as seen when the orbital image was taken."""
        return (self.dem if self.dem_orbital is None else self.dem_orbital,
                self.albedo if self.albedo_orbital is None else self.albedo_orbital)


def fractal_noise(rng: np.random.Generator, shape: tuple[int, int], res_m: float, beta: float,
                  min_wavelength_m: float = 0.0, max_wavelength_m: float = 1e9) -> np.ndarray:
    """Zero-mean, unit-std Gaussian noise with power spectrum ~ f^-beta in a wavelength band."""
    fy = np.fft.fftfreq(shape[0], res_m)[:, None]
    fx = np.fft.rfftfreq(shape[1], res_m)[None, :]
    f = np.hypot(fy, fx)
    f[0, 0] = np.inf
    amp = f ** (-beta / 2.0)
    amp[(f > 1.0 / max(min_wavelength_m, 1e-9)) | (f < 1.0 / max_wavelength_m)] = 0.0
    spec = (rng.standard_normal(f.shape) + 1j * rng.standard_normal(f.shape)) * amp
    out = np.fft.irfft2(spec, s=shape)
    s = out.std()
    return (out - out.mean()) / (s if s > 0 else 1.0)


def _add_rocks(rng: np.random.Generator, dem: np.ndarray, albedo: np.ndarray, res_m: float,
               density_per_m2: float, d_min: float, d_max: float, alpha: float = 2.5) -> None:
    """Stamp half-ellipsoid rocks with a power-law size distribution (in place)."""
    h, w = dem.shape
    n = rng.poisson(density_per_m2 * h * w * res_m * res_m)
    u = rng.random(n)
    # inverse CDF of a truncated power law p(d) ~ d^-alpha
    a1 = 1.0 - alpha
    d = (d_min ** a1 + u * (d_max ** a1 - d_min ** a1)) ** (1.0 / a1)
    ys, xs = rng.random(n) * h, rng.random(n) * w
    heights = d * rng.uniform(0.3, 0.6, n)
    elong = rng.uniform(0.7, 1.0, n)
    angle = rng.uniform(0, math.pi, n)
    tone = rng.uniform(-0.08, 0.10, n)
    for k in range(n):
        rad = d[k] / 2 / res_m
        r = int(math.ceil(rad)) + 1
        y0, x0 = int(ys[k]), int(xs[k])
        ya, yb, xa, xb = max(y0 - r, 0), min(y0 + r + 1, h), max(x0 - r, 0), min(x0 + r + 1, w)
        if ya >= yb or xa >= xb:
            continue
        # a column and a row broadcast, not np.mgrid's two full grids: the same values, element by element
        dy = np.arange(ya, yb)[:, None] + 0.5 - ys[k]
        dx = np.arange(xa, xb)[None, :] + 0.5 - xs[k]
        c, s = math.cos(angle[k]), math.sin(angle[k])
        u1, u2 = (c * dx + s * dy) / rad, (-s * dx + c * dy) / (rad * elong[k])
        q = 1.0 - u1 * u1 - u2 * u2
        inside = q > 0
        bump = heights[k] * np.sqrt(np.where(inside, q, 0.0))
        patch = dem[ya:yb, xa:xb]
        base = patch[inside].min() if inside.any() else 0.0
        top = np.where(inside, base + bump, -np.inf)
        np.maximum(patch, top, out=patch)
        albedo[ya:yb, xa:xb][inside] += tone[k]


def _add_rocks_vectorised(rng: np.random.Generator, dem: np.ndarray, albedo: np.ndarray, res_m: float,
                          density_per_m2: float, d_min: float, d_max: float, alpha: float = 2.5) -> None:
    """The same rock population as ``_add_rocks`` (the same random draws), stamped in batches.

    Each rock stands on the lowest ground under it before any rock was added (``_add_rocks`` uses the
    ground as stamped so far), so overlapping rocks differ slightly; about 20 times faster."""
    h, w = dem.shape
    n = rng.poisson(density_per_m2 * h * w * res_m * res_m)
    u = rng.random(n)
    a1 = 1.0 - alpha
    d = (d_min ** a1 + u * (d_max ** a1 - d_min ** a1)) ** (1.0 / a1)
    ys, xs = rng.random(n) * h, rng.random(n) * w
    heights = d * rng.uniform(0.3, 0.6, n)
    elong = rng.uniform(0.7, 1.0, n)
    angle = rng.uniform(0, math.pi, n)
    tone = rng.uniform(-0.08, 0.10, n)
    if n == 0:
        return
    ground = dem.copy()
    rad = d / 2 / res_m
    half = np.ceil(rad).astype(int) + 1
    for size in np.unique(half):  # one batch per patch size keeps the padding small
        k = np.nonzero(half == size)[0]
        off = np.arange(-size, size + 1)
        yy = np.floor(ys[k]).astype(int)[:, None, None] + off[None, :, None]
        xx = np.floor(xs[k]).astype(int)[:, None, None] + off[None, None, :]
        dy, dx = yy + 0.5 - ys[k][:, None, None], xx + 0.5 - xs[k][:, None, None]
        c, s_ = np.cos(angle[k])[:, None, None], np.sin(angle[k])[:, None, None]
        r = rad[k][:, None, None]
        u1, u2 = (c * dx + s_ * dy) / r, (-s_ * dx + c * dy) / (r * elong[k][:, None, None])
        q = 1.0 - u1 * u1 - u2 * u2
        inside = (q > 0) & (yy >= 0) & (yy < h) & (xx >= 0) & (xx < w)
        yi, xi = np.broadcast_arrays(np.clip(yy, 0, h - 1), np.clip(xx, 0, w - 1))
        base = np.where(inside, ground[yi, xi], np.inf).min(axis=(1, 2))
        top = base[:, None, None] + heights[k][:, None, None] * np.sqrt(np.where(inside, q, 0.0))
        sel = np.nonzero(inside)
        flat = yi[sel] * w + xi[sel]
        np.maximum.at(dem.reshape(-1), flat, top[sel].astype(dem.dtype))
        np.add.at(albedo.reshape(-1), flat, np.broadcast_to(tone[k][:, None, None], inside.shape)[sel])


def _ripples(rng: np.random.Generator, shape: tuple[int, int], res_m: float, relief: np.ndarray,
             texture: np.ndarray, albedo_lf: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Megaripples: sinuous periodic crests with defects on low relief; brighter coarse crests."""
    wavelength = rng.uniform(3.0, 6.0)
    direction = rng.uniform(0, math.pi)
    amp = rng.uniform(0.1, 0.3)
    yy, xx = np.mgrid[0:shape[0], 0:shape[1]] * res_m
    # crest sinuosity and defects: the phase wanders by a wavelength over some tens of metres
    warp = 0.8 * fractal_noise(rng, shape, res_m, beta=3.0, min_wavelength_m=8.0)
    phase = (xx * math.cos(direction) + yy * math.sin(direction)) / wavelength + warp
    frac = phase - np.floor(phase)
    profile = np.where(frac < 0.65, frac / 0.65, (1.0 - frac) / 0.35)
    profile = profile * profile * (3 - 2 * profile)
    strength = np.clip(0.75 + 0.5 * fractal_noise(rng, shape, res_m, beta=3.0, min_wavelength_m=15.0), 0.2, 1.2)
    dem = amp * strength * profile + 0.2 * relief + 0.005 * texture
    albedo = 0.25 + 0.02 * strength * profile + 0.004 * albedo_lf + 0.003 * texture
    return dem, albedo


def _tracks(rng: np.random.Generator, shape: tuple[int, int], res_m: float,
            centre_m: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A gently curving drive through the centre (or ``centre_m``, metres x east, y south from the corner):
    (path (n, 2) metres, depth map 0..1)."""
    h, w = shape
    cx, cy = (w * res_m / 2, h * res_m / 2) if centre_m is None else centre_m
    heading = rng.uniform(0, 2 * math.pi)
    curv = rng.uniform(-0.01, 0.01)
    s = np.arange(-0.75 * max(h, w) * res_m, 0.75 * max(h, w) * res_m, 0.5)
    ang = heading + curv * s
    dx, dy = np.cos(ang) * 0.5, np.sin(ang) * 0.5
    x = cx + np.cumsum(dx) - np.cumsum(dx)[len(s) // 2]
    y = cy + np.cumsum(dy) - np.cumsum(dy)[len(s) // 2]
    path = np.stack([x, y], axis=1)
    # distance of every cell to the path: rasterise a dense sampling of it
    # and take the Euclidean distance transform (exact to a cell)
    dense = np.concatenate([path + t * np.stack([dx, dy], 1) for t in np.linspace(0, 1, 8)])
    cells = np.floor(dense / res_m).astype(int)
    keep = (cells[:, 0] >= 0) & (cells[:, 0] < w) & (cells[:, 1] >= 0) & (cells[:, 1] < h)
    off_path = np.ones(shape, bool)
    off_path[cells[keep, 1], cells[keep, 0]] = False
    dist = ndimage.distance_transform_edt(off_path) * res_m
    half_gauge, half_width = 1.2, 0.23  # wheel track centres 2.4 m apart, 0.46 m wide
    depth = np.clip(1.0 - np.abs(dist - half_gauge) / half_width, 0.0, 1.0) ** 0.5
    return path, depth


def make_world(kind: str, seed: int | list[int], *, size_m: float | tuple[float, float] = 128.0,
               res_m: float = 0.125, origin: tuple[float, float] | None = None,
               latitude_deg: float = JEZERO_LATITUDE_DEG, fast_rocks: bool = False,
               track_centre_m: tuple[float, float] | None = None) -> World:
    """A deterministic synthetic terrain patch of ``size_m`` true metres
    (a square side, or (height, width)).

    ``origin`` is the map (easting, northing) of the top-left corner; by
    default a seed-dependent spot in the Jezero area. ``seed`` may be a list
    of integers (the realistic benchmark's per-case entropy). ``fast_rocks``
    stamps the same rocks in batches (``_add_rocks_vectorised``);
    ``track_centre_m`` (x east, y south from the corner) is a point the
    fresh tracks pass through (default: the centre).
    """
    add_rocks = _add_rocks_vectorised if fast_rocks else _add_rocks
    if kind not in KINDS:
        raise ValueError(f"unknown terrain kind {kind!r}; choose one of {', '.join(KINDS)}")
    sh, sw = (size_m, size_m) if np.isscalar(size_m) else size_m  # type: ignore[misc]
    if not (res_m > 0 and sh / res_m >= 16 and sw / res_m >= 16):
        raise ValueError("size_m and res_m must be positive with at least 16 cells per side")
    entropy = [int(x) for x in seed] if isinstance(seed, (list, tuple)) else [int(seed)]
    rng = np.random.default_rng([KINDS.index(kind), *entropy])
    shape = (int(round(sh / res_m)), int(round(sw / res_m)))
    if origin is None:
        origin = (JEZERO_EASTING_M + float(rng.integers(-5000, 5000)),
                  JEZERO_NORTHING_M + float(rng.integers(-5000, 5000)))
    relief = fractal_noise(rng, shape, res_m, beta=3.0, min_wavelength_m=2.0)
    texture = fractal_noise(rng, shape, res_m, beta=1.5, max_wavelength_m=4.0)
    albedo_lf = fractal_noise(rng, shape, res_m, beta=2.0, min_wavelength_m=1.0)
    track_path = None
    dem_orb = alb_orb = None
    if kind in ("rocky", "tracks"):
        dem = 0.7 * relief + 0.02 * texture
        albedo = 0.24 + 0.035 * albedo_lf + 0.01 * texture
        patches = fractal_noise(rng, shape, res_m, beta=3.0, min_wavelength_m=1.0) > 0.8
        albedo += 0.05 * patches
        dens = 0.20 if kind == "rocky" else 0.08
        add_rocks(rng, dem, albedo, res_m, dens, 0.25, 2.0)
    elif kind == "plains":
        dem = 0.25 * relief + 0.01 * texture
        albedo = 0.25 + 0.006 * albedo_lf + 0.004 * texture
        add_rocks(rng, dem, albedo, res_m, 0.003, 0.2, 0.5)
    elif kind == "ripples":
        dem, albedo = _ripples(rng, shape, res_m, relief, texture, albedo_lf)
        add_rocks(rng, dem, albedo, res_m, 0.002, 0.2, 0.5)
    else:  # dunes
        wavelength = rng.uniform(5.0, 9.0)
        direction = rng.uniform(0, math.pi)
        yy, xx = np.mgrid[0:shape[0], 0:shape[1]] * res_m
        warp = 0.4 * fractal_noise(rng, shape, res_m, beta=3.0, min_wavelength_m=10.0)
        phase = (xx * math.cos(direction) + yy * math.sin(direction)) / wavelength + warp
        frac = phase - np.floor(phase)
        # asymmetric ridge: long gentle stoss slope, short steep lee slope
        profile = np.where(frac < 0.75, frac / 0.75, (1.0 - frac) / 0.25)
        profile = profile * profile * (3 - 2 * profile)
        amp = rng.uniform(0.5, 0.9)
        dem = amp * profile + 0.4 * relief + 0.005 * texture
        albedo = 0.26 + 0.01 * profile + 0.003 * albedo_lf + 0.002 * texture
        add_rocks(rng, dem, albedo, res_m, 0.001, 0.2, 0.4)
    dem = dem.astype(np.float32)
    albedo = np.clip(albedo, 0.05, 0.6).astype(np.float32)
    if kind == "tracks":
        dem_orb, alb_orb = dem.copy(), albedo.copy()
        track_path, depth = _tracks(rng, shape, res_m, track_centre_m)
        dem = (dem - 0.03 * depth).astype(np.float32)
        albedo = (albedo * (1.0 - 0.18 * depth)).astype(np.float32)
    return World(kind=kind, seed=entropy[-1], dem=dem, albedo=albedo, res_m=float(res_m),
                 origin=(float(origin[0]), float(origin[1])), latitude_deg=float(latitude_deg),
                 dem_orbital=dem_orb, albedo_orbital=alb_orb, track_path=track_path)
