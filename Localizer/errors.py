"""Exceptions raised by the localizer.

Every problem with the caller's input is reported as a subclass of
``LocalizerError`` (itself a ``ValueError``) whose message names the problem,
so the onboard program and the CLI can report it instead of crashing.
"""


class LocalizerError(ValueError):
    """Base class of every error the localizer reports about its input."""


class InputError(LocalizerError):
    """An array, option or prior has the wrong type, shape or value."""


class SearchRegionError(LocalizerError):
    """The search disk lies outside the map or entirely in its masked area."""


class MapPackageError(LocalizerError):
    """A map package is missing, corrupt, truncated or of an unknown version."""
