"""Confidence of a match from the shape of its cost surface.

quality      distinctiveness of the minimum: (s2 - s0) / (median - s0), where
             s0 is the best cost, s2 the best cost farther than
             ``exclusion_m`` from it and the median is that of the whole
             search disk.  1 = a single sharp basin, 0 = an equal rival.
ambiguous    quality below ``ambiguity_threshold``: the surface has no
             unique minimum (feature-poor plains, repetitive dunes).
uncertainty  ``floor_m + width_gain * width`` where width is the equivalent
             radius of the basin around the best in which the cost stays
             within ``width_level`` of the spread; for an ambiguous surface it
             grows to the farthest rival.  The constants are calibrated on the
             benchmark (Localizer.bench) so that the reported uncertainty
             covers the true error in >= 99 % of nominal cases.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import ndimage


@dataclasses.dataclass(frozen=True)
class ConfidenceModel:
    exclusion_m: float = 2.0
    ambiguity_threshold: float = 0.15
    width_level: float = 0.1
    floor_m: float = 0.1
    width_gain: float = 1.0


@dataclasses.dataclass(frozen=True)
class Confidence:
    quality: float
    ambiguous: bool
    uncertainty_m: float
    second_score: float
    width_m: float


def assess(surface: np.ndarray, i: int, j: int, res_m: float,
           model: ConfidenceModel = ConfidenceModel()) -> Confidence:
    finite = np.isfinite(surface)
    s0 = float(surface[i, j])
    med = float(np.median(surface[finite]))
    spread = med - s0
    yy, xx = np.ogrid[:surface.shape[0], :surface.shape[1]]
    dist2 = ((yy - i) ** 2 + (xx - j) ** 2).astype(np.float64)  # pixels^2
    outside = finite & (dist2 > (model.exclusion_m / res_m) ** 2)
    s2 = float(surface[outside].min()) if outside.any() else med
    if not spread > 0:
        return Confidence(0.0, True, float(np.sqrt(dist2[finite].max())) * res_m, s2, float("nan"))
    quality = float(np.clip((s2 - s0) / spread, 0.0, 1.0))
    basin = finite & (surface <= s0 + model.width_level * spread)
    labels, _ = ndimage.label(basin)
    width_m = float(np.sqrt(np.count_nonzero(labels == labels[i, j]) / np.pi) * res_m)
    uncertainty = model.floor_m + model.width_gain * width_m
    ambiguous = quality < model.ambiguity_threshold
    if ambiguous:
        rivals = finite & (surface <= s0 + model.ambiguity_threshold * spread)
        uncertainty = max(uncertainty, float(np.sqrt(dist2[rivals].max())) * res_m + model.floor_m)
    return Confidence(quality, bool(ambiguous), float(uncertainty), s2, width_m)
