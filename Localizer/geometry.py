"""Map-frame geometry: the equidistant cylindrical easting scale.

The orbital map uses an equidistant cylindrical projection whose easting is
true to scale only at the latitude of true scale phi0 (18.4663 deg for the
Jezero Crater projection).  At latitude phi one true metre eastward spans
k = cos(phi0) / cos(phi) map metres, while northing is true everywhere.
"""

from __future__ import annotations

import math

from .errors import InputError

JEZERO_LATITUDE_TRUE_SCALE_DEG = 18.4663


def easting_scale(latitude_deg: float | None,
                  latitude_true_scale_deg: float = JEZERO_LATITUDE_TRUE_SCALE_DEG) -> float:
    """Map easting metres per true metre east at ``latitude_deg``.

    ``None`` means the latitude is unknown and no correction is applied.
    """
    if latitude_deg is None:
        return 1.0
    for name, value in (("latitude_deg", latitude_deg),
                        ("latitude_true_scale_deg", latitude_true_scale_deg)):
        if not math.isfinite(value) or abs(value) >= 89.0:
            raise InputError(f"{name} must be a finite latitude within +-89 deg, got {value!r}")
    return math.cos(math.radians(latitude_true_scale_deg)) / math.cos(math.radians(latitude_deg))
