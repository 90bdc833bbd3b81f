"""Localizer: onboard global localization of a rover on an orbital map (Censible).

Public API (stable; see README.md):
    OrbitalMap, Orthomosaic, MatchResult, match
    LocalizerError, InputError, SearchRegionError, MapPackageError
    Localizer.mappackage.save_map_package / load_map_package
    Localizer.synthetic.make_world and friends
    orthomosaic_from_panorama (the stereo pipeline, Localizer.stereo)
"""

from .errors import InputError, LocalizerError, MapPackageError, SearchRegionError
from .matcher import METHODS, match
from .model import MatchResult, OrbitalMap, Orthomosaic

__all__ = ["OrbitalMap", "Orthomosaic", "MatchResult", "match", "METHODS",
           "LocalizerError", "InputError", "SearchRegionError", "MapPackageError",
           "orthomosaic_from_panorama"]


def __getattr__(name: str):
    # The stereo pipeline pulls in OpenCV: import it only when it is asked for.
    if name == "orthomosaic_from_panorama":
        from .stereo import orthomosaic_from_panorama
        return orthomosaic_from_panorama
    raise AttributeError(f"module 'Localizer' has no attribute {name!r}")
