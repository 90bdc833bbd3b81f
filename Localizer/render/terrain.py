"""A gridded terrain (fine DEM + albedo) in map coordinates, and fast bilinear sampling of it.

The grid follows the orbital map's convention: ``origin`` is the (easting, northing) of the top-left corner
of the top-left cell, rows run south and columns east, so cell (r, c) is centred on
(e0 + (c + 0.5) res, n0 - (r + 0.5) res).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

# cv2.remap output dimensions must stay below SHRT_MAX; long sample lists are folded into rows of this width.
_FOLD = 4096


@dataclass
class Terrain:
    dem: np.ndarray
    albedo: np.ndarray
    res_m: float
    origin: tuple[float, float] = (0.0, 0.0)
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.dem = np.ascontiguousarray(self.dem, dtype=np.float32)
        self.albedo = np.ascontiguousarray(self.albedo, dtype=np.float32)
        if self.dem.shape != self.albedo.shape or self.dem.ndim != 2:
            raise ValueError(f"dem {self.dem.shape} and albedo {self.albedo.shape} must be equal 2-D grids")
        if not self.res_m > 0:
            raise ValueError("terrain res_m must be positive")

    @classmethod
    def from_world(cls, world) -> "Terrain":
        """Wrap any object with ``dem``, ``albedo``, ``res_m`` and ``origin`` attributes (e.g. a synthetic world)."""
        return cls(np.asarray(world.dem), np.asarray(world.albedo), float(world.res_m), tuple(world.origin))

    @property
    def shape(self) -> tuple[int, int]:
        return self.dem.shape

    def extent(self) -> tuple[float, float, float, float]:
        """(e_min, e_max, n_min, n_max) of the grid."""
        e0, n0 = self.origin
        h, w = self.dem.shape
        return e0, e0 + w * self.res_m, n0 - h * self.res_m, n0

    def to_pixel(self, e: np.ndarray, n: np.ndarray, level: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Continuous (column, row) coordinates of map points, at a pyramid level (2^level coarser)."""
        scale = 2.0 ** level
        u = (np.asarray(e) - self.origin[0]) / (self.res_m * scale) - 0.5
        v = (self.origin[1] - np.asarray(n)) / (self.res_m * scale) - 0.5
        return u, v

    def gradient(self) -> tuple[np.ndarray, np.ndarray]:
        """(dz/de, dz/dn) grids, cached."""
        if "grad" not in self._cache:
            gr, gc = np.gradient(self.dem.astype(np.float64))
            self._cache["grad"] = ((gc / self.res_m).astype(np.float32), (-gr / self.res_m).astype(np.float32))
        return self._cache["grad"]

    def albedo_pyramid(self, levels: int = 5) -> list[np.ndarray]:
        """Albedo at 1, 1/2, 1/4 ... resolution so distant pixels average the texture instead of aliasing."""
        if "pyr" not in self._cache:
            pyr = [self.albedo]
            for _ in range(levels - 1):
                if min(pyr[-1].shape) < 8:
                    break
                pyr.append(cv2.pyrDown(pyr[-1]))
            self._cache["pyr"] = pyr
        return self._cache["pyr"]

    def height_at(self, e: float, n: float) -> float:
        return float(sample(self.dem, *self.to_pixel(np.array([e]), np.array([n])))[0])


def sample(grid: np.ndarray, u: np.ndarray, v: np.ndarray, border: int = cv2.BORDER_REPLICATE) -> np.ndarray:
    """Bilinear samples of a float32 grid at (column u, row v), any shape, edges replicated (or wrapped)."""
    shape = np.shape(u)
    uf = np.asarray(u, dtype=np.float32).ravel()
    vf = np.asarray(v, dtype=np.float32).ravel()
    n = uf.size
    if n == 0:
        return np.zeros(shape, dtype=np.float32)
    rows = -(-n // _FOLD)
    pad = rows * _FOLD - n
    if pad:
        uf = np.concatenate([uf, np.zeros(pad, np.float32)])
        vf = np.concatenate([vf, np.zeros(pad, np.float32)])
    out = cv2.remap(grid, uf.reshape(rows, _FOLD), vf.reshape(rows, _FOLD), cv2.INTER_LINEAR,
                    borderMode=border)
    return out.ravel()[:n].reshape(shape)


@dataclass
class DetailTexture:
    """Sub-grid albedo texture (sand, pebbles) that a DEM/albedo grid of ~0.1 m cannot hold.

    NavCam resolves ~5 mm at 2 m range, so without it the near field is a magnified, smooth bilinear
    surface with nothing for stereo to lock onto. Two tiles at incommensurate scales and angles avoid a
    visible period; a pyramid fades the texture to its mean once a pixel covers many texels.
    """

    seed: int = 0
    texel_m: float = 0.01
    size: int = 512
    amplitude: float = 0.12
    _pyr: list = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        rng = np.random.default_rng([int(self.seed), 77])
        pad = 8  # blur a wrapped copy so the tile stays seamless
        noise = np.pad(rng.standard_normal((self.size, self.size)).astype(np.float32), pad, mode="wrap")
        tile = cv2.GaussianBlur(noise, (0, 0), 1.2)[pad:-pad, pad:-pad].copy()
        tile /= tile.std()
        self._pyr = [tile]
        while self._pyr[-1].shape[0] > 8:
            self._pyr.append(cv2.resize(self._pyr[-1], None, fx=0.5, fy=0.5, interpolation=cv2.INTER_AREA))

    def factor(self, e: np.ndarray, n: np.ndarray, footprint_m: np.ndarray) -> np.ndarray:
        """Multiplicative albedo factor 1 + a * texture at points with the given pixel footprints."""
        out = np.zeros(np.shape(e), np.float32)
        for scale, ang in ((1.0, 0.0), (1.73, 0.64)):
            c, s = np.cos(ang), np.sin(ang)
            x = (c * e + s * n) / (self.texel_m * scale)
            y = (-s * e + c * n) / (self.texel_m * scale)
            level = np.log2(np.maximum(footprint_m / (self.texel_m * scale), 1.0))
            k = np.clip(np.rint(level).astype(int), 0, len(self._pyr))  # past the last level: mean 0
            for lv in range(len(self._pyr)):
                sel = k == lv
                if not np.any(sel):
                    continue
                size = self._pyr[lv].shape[0]
                f = 2.0 ** lv
                u = np.mod(x[sel] / f, size)
                v = np.mod(y[sel] / f, size)
                out[sel] += sample(self._pyr[lv], u, v, cv2.BORDER_WRAP)
        return 1.0 + np.float32(self.amplitude / np.sqrt(2.0)) * out
