"""``match``: register the rover orthomosaic on the orbital map over a search disk.

Pipeline: resample the orthomosaic onto the map grid (resolution and easting
scale), score every integer offset in the search disk with the chosen
appearance measure plus the weighted DEM term, take the minimum, refine it
with a quadratic fit and judge the surface (confidence).
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from . import baselines, census, confidence, demcost, relight
from .errors import InputError, SearchRegionError
from .geometry import easting_scale
from .model import MatchResult, OrbitalMap, Orthomosaic, _pair
from .resample import extract, to_map_grid, valid_bbox
from .subpixel import quadratic_peak

METHODS = ("census", "ncc", "mi", "dem")

# Default weights of the appearance and DEM costs per method.  The census
# cost is a mismatch fraction (about 0.5 for unrelated images), the DEM cost
# an RMS residual in metres; 1.0 : 0.25 puts more weight on appearance, as the
# paper does, and was the best of the weight sweep on the nominal benchmark
# set (README).  The baselines are plain appearance correlators (as compared
# in the paper's Fig. 8), so their DEM weight is 0 unless given.
DEFAULT_WEIGHTS = {
    "census": (1.0, 0.25),
    "ncc": (1.0, 0.0),
    "mi": (1.0, 0.0),
    "dem": (0.0, 1.0),
}

# With both suns known and far apart, shading no longer matches between the
# images while the DEM is unaffected by light, so the census DEM weight ramps
# from its default at a 30 deg azimuth difference to HARD_DEM_WEIGHT at 90 deg,
# and the map is relit for the rover's sun.
HARD_DEM_WEIGHT = 4.0
RELIGHT_ABOVE_DEG = 30.0

# A real orbital DTM has correlated errors and artefacts as large as the relief that would place the rover:
# then its term adds noise, not information, however it is weighted. The default census DEM weight is
# scaled by the DEM surface's contrast (1 - best/median RMS over the disk): 0 below DEM_CONTRAST_MIN, in
# full from DEM_CONTRAST_FULL. Fitted on the calibration split of the realistic benchmark and on the
# original benchmark's calibration seeds (Localizer/README.md).
DEM_CONTRAST_MIN = 0.5
DEM_CONTRAST_FULL = 0.7
# The DEM term may also lift an answer's quality (a floor under its depth term, and past the sun cap below),
# but only from a higher contrast, DEM_LIFT_CONTRAST_MIN, rising to full at DEM_CONTRAST_FULL: a barely
# informative DEM term that agrees with a sun-biased appearance match must not make the answer look safe.
# Fitted on the calibration split (`python -m Localizer.benchcalib`, Localizer/README.md, "How the
# constants were chosen"): 439 cases kept the margin from 0.5 up, so it stays with the weight gate's.
DEM_LIFT_CONTRAST_MIN = 0.5

# Sun geometry: the quality of an appearance match is capped by a trust that falls linearly from 1 at
# SUN_TRUST_FULL_DEG of azimuth difference to 0 at MAX_SUN_DIFFERENCE_DEG, and its uncertainty grows by
# up to SUN_BIAS_M (calibrated).
SUN_TRUST_FULL_DEG = 50.0
MAX_SUN_DIFFERENCE_DEG = 80.0
SUN_BIAS_M = 2.8
# Fitted on the calibration split (Localizer/README.md, "How the constants were chosen"): the depth
# term gives the truth-outside-the-disc cases (spurious minima, depth <= 4.5) no quality; the
# uncertainty floor, width gain and SUN_BIAS_M give 97 % coverage of the unflagged calibration errors.
DEFAULT_CONFIDENCE = confidence.ConfidenceModel(depth_z0=5.0, depth_z1=8.0, floor_m=0.14, width_gain=0.2)

# Every option: (kind, low, high); a wrong type or range is an InputError naming the option.
_OPTION_SPEC: dict[str, tuple] = {
    "appearance_weight": (float, 0.0, 1e3), "dem_weight": (float, 0.0, 1e3), "min_overlap": (float, 0.0, 1.0),
    "relight": ("relight",), "mi_bins": (int, 2, 64), "workers": (int, 1, 16),
    "exclusion_m": (float, 0.0, 1e3), "ambiguity_threshold": (float, 0.0, 1.0), "width_level": (float, 0.0, 1.0),
    "floor_m": (float, 0.0, 1e3), "width_gain": (float, 0.0, 1e3), "depth_z0": (float, 0.0, 1e3),
    "depth_z1": (float, 0.0, 1e3), "dem_contrast_min": (float, 0.0, 1.0), "dem_contrast_full": (float, 0.0, 1.0),
    "dem_lift_contrast_min": (float, 0.0, 1.0),
    "max_sun_difference_deg": (float, 0.0, 180.0), "sun_bias_m": (float, 0.0, 100.0),
}
_CONFIDENCE_KEYS = ("exclusion_m", "ambiguity_threshold", "width_level", "floor_m", "width_gain", "depth_z0",
                    "depth_z1")
_OPTIONS = set(_OPTION_SPEC)


def check_options(options: dict[str, Any], prefix: str = "option ") -> dict[str, Any]:
    """The match options with their types and ranges checked (InputError naming the first bad one)."""
    from .untrusted import integer, number, short
    unknown = set(options) - _OPTIONS
    if unknown:
        raise InputError(f"unknown option(s) {sorted(map(str, unknown))} for match(); "
                         f"known: {', '.join(sorted(_OPTIONS))}")
    out: dict[str, Any] = {}
    for key, value in options.items():
        spec = _OPTION_SPEC[key]
        if spec[0] == "relight":
            if not (isinstance(value, bool) or value == "auto"):
                raise InputError(f"{prefix}relight must be true, false or 'auto', got {short(value)}")
            out[key] = value
        elif spec[0] is int:
            out[key] = integer(value, prefix + key, lo=spec[1], hi=spec[2])
        else:
            out[key] = number(value, prefix + key, lo=spec[1], hi=spec[2])
    return out


def match(orbital: OrbitalMap, ortho: Orthomosaic, *, prior: tuple[float, float],
          search_radius_m: float = 30.0, method: str = "census", **options: Any) -> MatchResult:
    """Estimate the rover position on ``orbital`` from ``ortho`` near ``prior``.

    Options: ``appearance_weight``, ``dem_weight`` (see DEFAULT_WEIGHTS),
    ``min_overlap`` (fraction of the template that must overlap valid map
    data, default 0.5), ``relight`` (True/False/"auto": re-shade the map for
    the rover's sun from the DEM; "auto" does so when both suns are known and
    differ by more than 30 deg in azimuth), ``mi_bins`` (16), ``workers``
    (FFT threads, 1), and the ConfidenceModel fields.  For census with both
    suns known the default DEM weight grows with their azimuth difference
    (HARD_DEM_WEIGHT).
    """
    t_start = time.perf_counter()
    surfaces, params = prepare(orbital, ortho, prior=prior, search_radius_m=search_radius_m, method=method,
                               **options)
    return decide(surfaces, params, t_start)


def prepare(orbital: OrbitalMap, ortho: Orthomosaic, *, prior: tuple[float, float],
            search_radius_m: float = 30.0, method: str = "census", **options: Any) -> tuple["Surfaces", "Decision"]:
    """Check the inputs and compute the cost surfaces of ``match`` (everything but the decision)."""
    if not isinstance(orbital, OrbitalMap):
        raise InputError(f"orbital must be an OrbitalMap, got {type(orbital).__name__}")
    if not isinstance(ortho, Orthomosaic):
        raise InputError(f"ortho must be an Orthomosaic, got {type(ortho).__name__}")
    prior_en = _pair("prior", prior)
    try:
        radius = float(search_radius_m)
    except (TypeError, ValueError):
        raise InputError(f"search_radius_m must be a number, got {search_radius_m!r}") from None
    res = orbital.appearance_res_m
    if not (math.isfinite(radius) and radius >= 2 * res):
        raise InputError(f"search_radius_m must be finite and at least two map pixels, got {search_radius_m!r}")
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    options = check_options(options)
    wa, wd = DEFAULT_WEIGHTS[method]
    daz = _sun_azimuth_difference(orbital.sun, ortho.sun)
    if method == "census" and daz is not None:
        ramp = min(max((daz - RELIGHT_ABOVE_DEG) / 60.0, 0.0), 1.0)
        wd = wd + ramp * (HARD_DEM_WEIGHT - wd)
    wa = float(options.get("appearance_weight", wa))
    wd = float(options.get("dem_weight", wd))
    relight_opt = options.get("relight", "auto")
    if relight_opt == "auto":
        do_relight = method != "dem" and daz is not None and daz > RELIGHT_ABOVE_DEG
    else:
        do_relight = relight_opt
    if not (math.isfinite(wa) and math.isfinite(wd) and wa >= 0 and wd >= 0 and wa + wd > 0):
        raise InputError(f"weights must be finite, non-negative and not both zero, got {wa}, {wd}")
    if method == "dem":
        wa = 0.0
    min_overlap = float(options.get("min_overlap", 0.5))
    if not 0.0 < min_overlap <= 1.0:
        raise InputError(f"min_overlap must be in (0, 1], got {min_overlap}")
    workers = int(options.get("workers", 1))
    conf_model = dataclasses.replace(DEFAULT_CONFIDENCE, **{k: float(options[k]) for k in _CONFIDENCE_KEYS
                                                            if k in options})
    # The default census DEM weight counts only as far as the DEM term is informative (see DEM_CONTRAST_*);
    # an explicit dem_weight is used as given.
    gate_dem = method == "census" and "dem_weight" not in options
    c_min = float(options.get("dem_contrast_min", DEM_CONTRAST_MIN))
    c_full = float(options.get("dem_contrast_full", DEM_CONTRAST_FULL))
    lift_min = float(options.get("dem_lift_contrast_min", DEM_LIFT_CONTRAST_MIN))
    max_daz = float(options.get("max_sun_difference_deg", MAX_SUN_DIFFERENCE_DEG))
    sun_bias = float(options.get("sun_bias_m", SUN_BIAS_M))

    _check_disk_on_map(orbital, prior_en, radius)
    k_east = easting_scale(ortho.latitude_deg, orbital.latitude_true_scale_deg)
    rp = int(math.floor(radius / res + 1e-9))
    e0, n0 = orbital.origin
    pr, pc = (n0 - prior_en[1]) / res, (prior_en[0] - e0) / res

    # --- appearance template on the map grid, rover at its centre ---
    ta, tav = to_map_grid(ortho.appearance, ortho.appearance_valid, ortho.res_m, res, k_east)
    ty, tx = ta.shape[0] / 2, ta.shape[1] / 2
    if method == "census":
        t_codes_full = census.census_transform(ta, tav)
        keep = (t_codes_full != 0).any(axis=0)
    else:
        keep = tav
    if keep.sum() < 9:
        raise InputError("the orthomosaic has too little valid appearance data to match (fewer than 9 pixels)")
    b = valid_bbox(keep)
    h, w = b[1] - b[0], b[3] - b[2]
    ty, tx = ty - b[0], tx - b[2]
    r0, c0 = int(round(pr - ty)), int(round(pc - tx))

    disk = _disk(rp)
    app = None
    if wa > 0:
        # One-pixel margin so that map census fields at the region border see
        # their real neighbours; it is cropped after the transform.
        reg, regv = extract(orbital.appearance, orbital.appearance_valid,
                            r0 - rp - 1, c0 - rp - 1, h + 2 * rp + 2, w + 2 * rp + 2)
        if not regv.any():
            raise SearchRegionError("the search disk lies entirely in the masked area of the map")
        if do_relight:
            reg = relight.relight_region(orbital, reg, regv, r0 - rp - 1, c0 - rp - 1, ortho.sun)
        if method == "census":
            m_codes = census.census_transform(reg, regv)[:, 1:-1, 1:-1]
            t_codes = t_codes_full[:, b[0]:b[1], b[2]:b[3]]
            mism, cnt = census.hamming_counts(t_codes, m_codes, workers=workers)
            total = int((t_codes != 0).sum())
            with np.errstate(invalid="ignore", divide="ignore"):
                app = mism / cnt
            app[cnt < min_overlap * total] = np.nan
        else:
            t = np.where(tav, ta, 0.0)[b[0]:b[1], b[2]:b[3]].astype(np.float64)
            tv = tav[b[0]:b[1], b[2]:b[3]]
            m, mv = reg[1:-1, 1:-1], regv[1:-1, 1:-1]
            if method == "ncc":
                app = baselines.ncc_cost_surface(t, tv, m, mv, min_overlap=min_overlap)
            else:
                bins = int(options.get("mi_bins", 16))
                if not 2 <= bins <= 64:
                    raise InputError(f"mi_bins must be between 2 and 64, got {bins}")
                app = baselines.mi_cost_surface(t, tv, m, mv, bins=bins, min_overlap=min_overlap)

    dem = None
    if wd > 0:
        dem = _dem_surface(orbital, ortho, k_east, r0, c0, rp, ty, tx, min_overlap)
        if dem is None and method == "dem":
            raise InputError("method 'dem' needs valid DEM data in both the orthomosaic and the map")
    surfaces = Surfaces(app, dem, disk, rp, res, r0, c0, ty, tx, e0, n0, k_east, prior_en, radius, daz,
                        bool(do_relight and app is not None), method)
    return surfaces, Decision(wa, wd, gate_dem, c_min, c_full, lift_min, max_daz, sun_bias, conf_model)


@dataclasses.dataclass
class Surfaces:
    """The cost surfaces of one match over the search disk and where they lie on the map."""

    app: np.ndarray | None
    dem: np.ndarray | None
    disk: np.ndarray
    rp: int
    res: float
    r0: int
    c0: int
    ty: float
    tx: float
    e0: float
    n0: float
    k_east: float
    prior: tuple[float, float]
    radius: float
    daz: float | None
    relit: bool
    method: str


@dataclasses.dataclass(frozen=True)
class Decision:
    """How the surfaces are combined and judged (the weights and the confidence constants)."""

    wa: float
    wd: float
    gate_dem: bool
    dem_contrast_min: float
    dem_contrast_full: float
    dem_lift_contrast_min: float
    max_sun_difference_deg: float
    sun_bias_m: float
    confidence: confidence.ConfidenceModel


def _ramp(x: float, lo: float, hi: float) -> float:
    """0 at or below lo, rising linearly to 1 at hi (a step at lo when hi <= lo)."""
    return float(np.clip((x - lo) / max(hi - lo, 1e-9), 0.0, 1.0))


def decide(surf: Surfaces, params: Decision, t_start: float | None = None) -> MatchResult:
    """Combine the surfaces, find the minimum, refine it and judge it.

    Split from the surface computation so that a calibration can try constants (thresholds, weights, the
    uncertainty model) on the same surfaces without recomputing them."""
    t_start = time.perf_counter() if t_start is None else t_start
    app, dem, disk, rp, res = surf.app, surf.dem, surf.disk, surf.rp, surf.res
    r0, c0, ty, tx, e0, n0, daz = surf.r0, surf.c0, surf.ty, surf.tx, surf.e0, surf.n0, surf.daz
    wa, wd, method, prior_en = params.wa, params.wd, surf.method, surf.prior
    dem_contrast = math.nan
    dem_trust = 0.0  # how far the DEM term alone can be trusted (0..1, from its contrast)
    dem_lift = 0.0  # how far it may lift the answer's quality (0..1, from a higher contrast)
    if wd <= 0:
        dem = None
    if dem is not None:
        dem_contrast = _contrast(dem, disk)
        dem_trust = _ramp(dem_contrast, params.dem_contrast_min, params.dem_contrast_full)
        dem_lift = _ramp(dem_contrast, params.dem_lift_contrast_min, params.dem_contrast_full)
        if params.gate_dem:
            wd *= dem_trust
            if wd == 0.0 and app is not None:
                dem = None
    dem_used = dem is not None
    if wa <= 0:
        app = None

    surface = np.zeros((2 * rp + 1, 2 * rp + 1))
    if app is not None:
        surface += wa * app
    if dem is not None:
        surface += wd * dem
    surface[~disk] = np.nan
    if not np.isfinite(surface).any():
        raise SearchRegionError(
            "no offset in the search disk overlaps enough valid map data: the disk lies outside the "
            "map or in its masked area")
    i, j = np.unravel_index(int(np.nanargmin(surface)), surface.shape)
    dy, dx, _ = quadratic_peak(surface, i, j)
    conf = confidence.assess(surface, i, j, res, params.confidence,
                             depth_floor=dem_lift if dem is not None else 0.0)
    quality = conf.quality
    uncertainty = conf.uncertainty_m
    if math.hypot(i - rp, j - rp) > rp - 1.5:
        # A minimum on the rim of the disk is most likely the slope of a
        # basin outside the search region, not the rover's position.
        quality = 0.0
    if daz is not None and app is not None:
        # The appearance of shading and shadows moves with the sun: the more the suns differ, the more an
        # appearance match can be biased (relighting from a 1 m DTM cannot move the shading of smaller
        # relief, and where albedo follows relief the bias is coherent). Trust falls from
        # SUN_TRUST_FULL_DEG to nothing at max_sun_difference_deg; the uncertainty grows with the difference.
        ramp = min(max((daz - RELIGHT_ABOVE_DEG) / (180.0 - RELIGHT_ABOVE_DEG), 0.0), 1.0)
        uncertainty += params.sun_bias_m * ramp * (1.0 - (dem_trust if dem is not None else 0.0))
        full = min(SUN_TRUST_FULL_DEG, params.max_sun_difference_deg)
        trust = (params.max_sun_difference_deg - daz) / max(params.max_sun_difference_deg - full, 1e-9)
        sun_trust = float(np.clip(trust, 0.0, 1.0)) if daz > full else 1.0
        # an answer that a trustworthy DEM term carries does not depend on the light
        quality = min(quality, max(sun_trust, dem_lift if dem is not None else 0.0))
    ambiguous = conf.ambiguous or quality < params.confidence.ambiguity_threshold
    row = r0 + (i - rp) + dy + ty
    col = c0 + (j - rp) + dx + tx
    east, north = e0 + col * res, n0 - row * res
    return MatchResult(
        easting=float(east), northing=float(north),
        offset=(float(east - prior_en[0]), float(north - prior_en[1])),
        quality=float(quality), ambiguous=bool(ambiguous), uncertainty_m=float(uncertainty),
        surface=surface, elapsed_s=time.perf_counter() - t_start, method=method, prior=prior_en,
        search_radius_m=surf.radius, surface_res_m=res,
        surface_center=(float(e0 + (c0 + tx) * res), float(n0 - (r0 + ty) * res)),
        best_score=float(surface[i, j]), second_score=conf.second_score, peak_width_m=conf.width_m,
        dem_used=dem_used, easting_scale=surf.k_east,
        weights={"appearance": wa if app is not None else 0.0, "dem": wd if dem_used else 0.0},
        relit=bool(surf.relit and app is not None), depth_z=conf.depth_z, dem_contrast=dem_contrast,
        sun_azimuth_difference_deg=math.nan if daz is None else float(daz))


def _contrast(cost: np.ndarray, disk: np.ndarray) -> float:
    """1 - best / median of a cost surface over the disk: how much of the misfit the best placement explains
    (near 1 for a DEM that pins the position, near 0 for one whose errors are as large as its relief)."""
    vals = cost[disk & np.isfinite(cost)]
    if vals.size == 0:
        return math.nan
    med = float(np.median(vals))
    return 1.0 - float(vals.min()) / med if med > 0 else 0.0


def _sun_azimuth_difference(a: tuple[float, float] | None, b: tuple[float, float] | None) -> float | None:
    if a is None or b is None:
        return None
    d = abs(a[0] - b[0]) % 360.0
    return min(d, 360.0 - d)


def _disk(rp: int) -> np.ndarray:
    yy, xx = np.mgrid[-rp:rp + 1, -rp:rp + 1]
    return yy * yy + xx * xx <= rp * rp


def _check_disk_on_map(orbital: OrbitalMap, prior: tuple[float, float], radius: float) -> None:
    e_min, e_max, n_min, n_max = orbital.bounds()
    de = max(e_min - prior[0], 0.0, prior[0] - e_max)
    dn = max(n_min - prior[1], 0.0, prior[1] - n_max)
    if math.hypot(de, dn) > radius:
        raise SearchRegionError(
            f"the search disk (prior {prior[0]:.2f} E, {prior[1]:.2f} N, radius {radius:g} m) lies "
            f"outside the map extent E [{e_min:.2f}, {e_max:.2f}], N [{n_min:.2f}, {n_max:.2f}]")


def _dem_surface(orbital: OrbitalMap, ortho: Orthomosaic, k_east: float, r0: int, c0: int, rp: int,
                 ty: float, tx: float, min_overlap: float) -> np.ndarray | None:
    """DEM RMS cost at every appearance offset (bilinear from the DEM-pixel placements)."""
    res, dres = orbital.appearance_res_m, orbital.dem_res_m
    td, tdv = to_map_grid(ortho.dem, ortho.dem_valid, ortho.dem_res_m, dres, k_east)
    if tdv.sum() < 3:
        return None
    tdy, tdx = td.shape[0] / 2, td.shape[1] / 2
    b = valid_bbox(tdv)
    td, tdv = td[b[0]:b[1], b[2]:b[3]], tdv[b[0]:b[1], b[2]:b[3]]
    tdy, tdx = tdy - b[0], tdx - b[2]
    hd, wd = td.shape
    offs = np.arange(-rp, rp + 1)
    p = (r0 + offs + ty) * res / dres - tdy  # DEM placement row of each appearance offset row
    q = (c0 + offs + tx) * res / dres - tdx
    i0, i1 = int(math.floor(p[0])) - 1, int(math.ceil(p[-1])) + 1
    j0, j1 = int(math.floor(q[0])) - 1, int(math.ceil(q[-1])) + 1
    reg, regv = extract(orbital.dem, orbital.dem_valid, i0, j0, i1 - i0 + hd, j1 - j0 + wd)
    if regv.sum() < 3:
        return None
    cost = demcost.dem_rms_surface(np.where(tdv, td, 0.0).astype(np.float64), tdv, reg, regv,
                                   min_overlap=min_overlap)
    return _bilinear_on_grid(cost, p - i0, q - j0)


def _bilinear_on_grid(a: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Bilinear samples of ``a`` on the grid rows x cols (separable: two 1-D passes).

    The sample coordinates lie inside ``a`` by construction of the DEM window.
    """
    ir = np.clip(np.floor(rows).astype(int), 0, a.shape[0] - 2)
    ic = np.clip(np.floor(cols).astype(int), 0, a.shape[1] - 2)
    fr = (rows - ir)[:, None]
    fc = (cols - ic)[None, :]
    tmp = (1 - fr) * a[ir] + fr * a[ir + 1]
    return (1 - fc) * tmp[:, ic] + fc * tmp[:, ic + 1]
