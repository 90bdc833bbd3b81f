"""Complete localization cases: world, orbital map, rover view, truth and prior."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..model import OrbitalMap, Orthomosaic
from .orbital import render_orbital
from .rover import RoverView, render_rover
from .terrain import World, make_world


@dataclasses.dataclass
class Case:
    kind: str
    seed: int
    world: World
    orbital: OrbitalMap
    ortho: Orthomosaic
    truth: tuple[float, float]
    prior: tuple[float, float]
    map_sun: tuple[float, float]
    rover_sun: tuple[float, float]

    @property
    def sun_azimuth_difference_deg(self) -> float:
        return sun_azimuth_difference_deg(self.map_sun, self.rover_sun)


def sun_azimuth_difference_deg(map_sun: tuple[float, float], rover_sun: tuple[float, float]) -> float:
    d = abs(map_sun[0] - rover_sun[0]) % 360.0
    return min(d, 360.0 - d)


def _case_rng(seed: int, max_sun_azimuth_diff_deg: float) -> np.random.Generator:
    return np.random.default_rng([int(seed), 4242, int(max_sun_azimuth_diff_deg)])


def _draw_suns(rng: np.random.Generator, max_sun_azimuth_diff_deg: float
               ) -> tuple[tuple[float, float], tuple[float, float]]:
    # HiRISE images Jezero in the mid-afternoon: sun in the west, fairly high
    map_sun = (float(rng.uniform(235.0, 285.0)), float(rng.uniform(35.0, 55.0)))
    daz = float(rng.uniform(-max_sun_azimuth_diff_deg, max_sun_azimuth_diff_deg))
    low = 20.0 if max_sun_azimuth_diff_deg > 30 else 30.0
    rover_sun = ((map_sun[0] + daz) % 360.0, float(rng.uniform(low, 60.0)))
    return map_sun, rover_sun


def case_suns(seed: int, *, max_sun_azimuth_diff_deg: float = 30.0
              ) -> tuple[tuple[float, float], tuple[float, float]]:
    """The (map, rover) suns of ``make_case(kind, seed, max_sun_azimuth_diff_deg=...)``, of any kind and
    search radius (they are drawn apart from the world), without rendering the case."""
    return _draw_suns(_case_rng(seed, max_sun_azimuth_diff_deg), max_sun_azimuth_diff_deg)


def make_case(kind: str, seed: int, *, max_sun_azimuth_diff_deg: float = 30.0,
              search_radius_m: float = 30.0, prior_error_fraction: float = 0.8,
              view: RoverView = RoverView()) -> Case:
    """A deterministic case; the prior error is uniform over a disk of
    ``prior_error_fraction * search_radius_m`` so the truth is in the search disk."""
    rng = _case_rng(seed, max_sun_azimuth_diff_deg)
    size = 2 * (search_radius_m + view.half_size_m + 8.0)
    size = math.ceil(size / 8.0) * 8.0
    world = make_world(kind, seed, size_m=size)
    map_sun, rover_sun = _draw_suns(rng, max_sun_azimuth_diff_deg)
    orbital = render_orbital(world, sun=map_sun, seed=seed)
    e_min, e_max, n_min, n_max = orbital.bounds()
    if world.track_path is not None:
        # stand on the drive path, near the middle of the world
        mid = len(world.track_path) // 2 + int(rng.integers(-6, 7))
        x, y = world.track_path[mid]
        k = (e_max - e_min) / world.size_m[1]
        truth = (world.origin[0] + k * x, world.origin[1] - y)
    else:
        truth = ((e_min + e_max) / 2 + rng.uniform(-3, 3), (n_min + n_max) / 2 + rng.uniform(-3, 3))
    ortho = render_rover(world, truth, sun=rover_sun, seed=seed, view=view,
                         latitude_true_scale_deg=orbital.latitude_true_scale_deg)
    rad = prior_error_fraction * search_radius_m * math.sqrt(rng.random())
    ang = rng.uniform(0, 2 * math.pi)
    prior = (truth[0] + rad * math.cos(ang), truth[1] + rad * math.sin(ang))
    return Case(kind, int(seed), world, orbital, ortho, (float(truth[0]), float(truth[1])),
                (float(prior[0]), float(prior[1])), map_sun, rover_sun)
