"""The world the simulated rover lives in: its true pose, the terrain and the sun.

The framework issue only fixes the shape: components that need the world (a NavCam that
renders the panorama at the true pose, a mobility model that moves the rover) implement
`bind_world(world)` and the system hands them this object at start. Later issues fill it in.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass
class Pose:
    easting: float = 0.0
    northing: float = 0.0
    elevation: float = 0.0
    yaw_deg: float = 0.0
    pitch_deg: float = 0.0
    roll_deg: float = 0.0


@dataclass
class Sun:
    azimuth_deg: float = 225.0      # mid-afternoon
    elevation_deg: float = 35.0


@dataclass
class World:
    true_pose: Pose = field(default_factory=Pose)
    sun: Sun = field(default_factory=Sun)
    terrain: Any = None             # e.g. a Localizer.synthetic world (DEM + albedo)
