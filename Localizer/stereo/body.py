"""The rover body as a few boxes in the rover frame.

The renderer draws it (the deck, RTG and wheels hide part of the view); the pipeline masks the pixels whose
rays hit it, as the flight system masks the rover from its NavCam images by pan/tilt.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# (min xyz, max xyz) in the rover frame (x forward, y left, z up, origin on the ground at the rover centre).
# Rough Mars 2020 proportions: ~3 m long, ~2.7 m wide, deck top ~1.1 m, RTG at the back, six wheels.
_WHEEL_X = (-1.05, 0.05, 1.15)
DEFAULT_BOXES: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] = (
    ((-1.30, -1.05, 0.65), (1.00, 1.05, 1.10)),   # body and deck
    ((-1.95, -0.35, 0.75), (-1.30, 0.35, 1.55)),  # RTG
) + tuple(((x - 0.26, s * 1.35 - 0.13, 0.0), (x + 0.26, s * 1.35 + 0.13, 0.52))
          for x in _WHEEL_X for s in (-1.0, 1.0))


@dataclass
class RoverBody:
    boxes: tuple = DEFAULT_BOXES
    albedo: float = 0.35
    _lo: np.ndarray = field(init=False, repr=False)
    _hi: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._lo = np.array([b[0] for b in self.boxes], dtype=np.float64)
        self._hi = np.array([b[1] for b in self.boxes], dtype=np.float64)

    def intersect(self, origin: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Nearest hit distance along unit ``dirs`` (N, 3) from ``origin`` (rover frame), inf if none,
        and the rover-frame normal of the face hit (N, 3)."""
        n = dirs.shape[0]
        # Component arrays in float32: the slab test is a few dozen element-wise passes per box.
        comps = []
        for k in range(3):
            c = dirs[:, k].astype(np.float32)
            c[np.abs(c) < 1e-9] = 1e-9  # no 0 * inf in the slab test
            comps.append(c)
        inv = [np.float32(1.0) / c for c in comps]
        best = np.full(n, np.inf, np.float32)
        face = np.full(n, -1, np.int8)
        for lo, hi in zip(self._lo, self._hi):
            t_near = None
            t_far = None
            axis = None
            for k in range(3):
                a = (np.float32(lo[k] - origin[k])) * inv[k]
                b = (np.float32(hi[k] - origin[k])) * inv[k]
                lo_t, hi_t = np.minimum(a, b), np.maximum(a, b)
                if t_near is None:
                    t_near, t_far, axis = lo_t, hi_t, np.zeros(n, np.int8)
                else:
                    later = lo_t > t_near
                    t_near = np.where(later, lo_t, t_near)
                    axis = np.where(later, np.int8(k), axis)
                    t_far = np.minimum(t_far, hi_t)
            hit = (t_near <= t_far) & (t_near > 0) & (t_near < best)
            best = np.where(hit, t_near, best)
            face = np.where(hit, axis, face)
        normal = np.zeros((n, 3))
        idx = np.nonzero(face >= 0)[0]
        ax = face[idx].astype(int)
        normal[idx, ax] = -np.sign(dirs[idx, ax])
        return best.astype(np.float64), normal

    def dilated(self, margin_m: float) -> "RoverBody":
        """The same body grown by ``margin_m`` on every side (masks keep clear of mismatches at its edges)."""
        boxes = tuple((tuple(np.subtract(lo, margin_m)), tuple(np.add(hi, margin_m))) for lo, hi in self.boxes)
        return RoverBody(boxes, self.albedo)

    def ray_mask(self, origin: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        """True for rays (N, 3, rover frame) from ``origin`` that hit the body before 10 m."""
        out = np.zeros(dirs.shape[0], bool)
        # The body lies below the mast head: only rays going down can reach it.
        down = np.nonzero(dirs[:, 2] < 0)[0]
        if down.size:
            t, _ = self.intersect(origin, dirs[down])
            out[down] = t < 10.0
        return out
