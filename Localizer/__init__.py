"""Localizer: onboard global localization of a rover on an orbital map (Censible).

Public API (stable; see README.md):
    OrbitalMap, Orthomosaic, MatchResult, match
    LocalizerError, InputError, SearchRegionError, MapPackageError
    Localizer.mappackage.save_map_package / load_map_package
    Localizer.synthetic.make_world and friends
"""

from .errors import InputError, LocalizerError, MapPackageError, SearchRegionError
from .matcher import METHODS, match
from .model import MatchResult, OrbitalMap, Orthomosaic

__all__ = ["OrbitalMap", "Orthomosaic", "MatchResult", "match", "METHODS",
           "LocalizerError", "InputError", "SearchRegionError", "MapPackageError"]
