"""Synthetic data for the localizer, deterministic from a seed.

make_world(kind, seed, ...) -> World      terrain (fine DEM + albedo, origin, res)
render_orbital(world, sun=..., ...)       OrbitalMap like a HiRISE orthomosaic + DTM
render_rover(world, position, sun=...)    rover Orthomosaic seen from the mast
make_case(kind, seed, ...)                a full test case with truth and prior
"""

from .terrain import KINDS, World, fractal_noise, make_world
from .orbital import render_orbital

__all__ = ["KINDS", "World", "make_world", "fractal_noise", "render_orbital"]

from .rover import RoverView, render_rover  # noqa: E402
from .cases import Case, make_case  # noqa: E402

__all__ += ["RoverView", "render_rover", "Case", "make_case"]
