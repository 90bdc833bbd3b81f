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
             grows to the farthest rival.  The matcher's constants
             (matcher.DEFAULT_CONFIDENCE) are fitted on the realistic
             benchmark's calibration split (Localizer/README.md).
"""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np


@dataclasses.dataclass(frozen=True)
class ConfidenceModel:
    exclusion_m: float = 2.0
    ambiguity_threshold: float = 0.15
    width_level: float = 0.1
    floor_m: float = 0.1
    width_gain: float = 1.0
    # depth of the minimum below the typical cost, in robust standard deviations of the surface
    # (z = (median - s0) / (1.4826 MAD)): quality is at most (z - depth_z0) / (depth_z1 - depth_z0), so a
    # minimum that barely stands out of the noise of the surface is ambiguous however far its rivals are
    depth_z0: float = 0.0
    depth_z1: float = 0.0   # <= depth_z0: no depth term


@dataclasses.dataclass(frozen=True)
class Confidence:
    quality: float
    ambiguous: bool
    uncertainty_m: float
    second_score: float
    width_m: float
    depth_z: float = float("nan")
    rival_ratio: float = float("nan")


def assess(surface: np.ndarray, i: int, j: int, res_m: float,
           model: ConfidenceModel = ConfidenceModel(), depth_floor: float = 0.0) -> Confidence:
    """Judge the minimum (i, j) of a cost surface. ``depth_floor`` (0..1) is the least the depth term may
    give: the matcher passes how far a DEM term that carries the answer can be trusted on its own (a
    DEM-dominated surface is smooth, so its minimum stands out little in robust standard deviations)."""
    finite = np.isfinite(surface)
    s0 = float(surface[i, j])
    vals = surface[finite]
    med = float(np.median(vals))
    spread = med - s0
    mad = 1.4826 * float(np.median(np.abs(vals - med)))
    depth_z = spread / mad if mad > 0 else (np.inf if spread > 0 else 0.0)
    yy, xx = np.ogrid[:surface.shape[0], :surface.shape[1]]
    dist2 = ((yy - i) ** 2 + (xx - j) ** 2).astype(np.float64)  # pixels^2
    outside = finite & (dist2 > (model.exclusion_m / res_m) ** 2)
    s2 = float(surface[outside].min()) if outside.any() else med
    if not spread > 0:
        return Confidence(0.0, True, float(np.sqrt(dist2[finite].max())) * res_m, s2, float("nan"), 0.0, 0.0)
    rival = float(np.clip((s2 - s0) / spread, 0.0, 1.0))
    quality = rival
    if model.depth_z1 > model.depth_z0:
        depth_q = float(np.clip((depth_z - model.depth_z0) / (model.depth_z1 - model.depth_z0), 0.0, 1.0))
        quality = min(quality, max(depth_q, depth_floor))
    basin = finite & (surface <= s0 + model.width_level * spread)
    _, labels = cv2.connectedComponents(basin.astype(np.uint8), connectivity=4)  # as ndimage.label's default
    width_m = float(np.sqrt(np.count_nonzero(labels == labels[i, j]) / np.pi) * res_m)
    uncertainty = model.floor_m + model.width_gain * width_m
    ambiguous = quality < model.ambiguity_threshold
    if ambiguous:
        rivals = finite & (surface <= s0 + model.ambiguity_threshold * spread)
        uncertainty = max(uncertainty, float(np.sqrt(dist2[rivals].max())) * res_m + model.floor_m)
    return Confidence(quality, bool(ambiguous), float(uncertainty), s2, width_m, float(depth_z), rival)
