"""Realistic benchmark cases: a map/rover mismatch as hard as Mars (issue 17).

The original synthetic cases flatter the matcher: the orbital DTM is smoothed truth plus 5 cm of white
noise, the orbital image, the rover view and the relighting share one photometric model, the rover DEM
is almost exact and the truth is always well inside the search disc. Here every one of those is replaced
by what real data does, with the ranges below (``Realism``; every case draws its own values, seeded):

orbital DTM      smoothed truth (stereo DTM, 1 m posts) + spatially correlated error (0.2-0.5 m RMS, 5-20 m
                 correlation length) + artefact patches (pits and mounds 0.5-2 m high, 2-7 m across) + a
                 mosaic seam step in some maps + holes (no data) + 5 cm noise, and an image-to-DTM
                 registration error (0.15 m per axis)
orbital image    its own photometric function (lunar-Lambert with a random limb-darkening weight, an
                 atmosphere: attenuated direct light, diffuse sky light, additive haze), a slightly
                 off-nadir view, soft shadows, an anisotropic PSF, shot/read noise, 10-bit quantisation
                 and a gamma stretch to 8 bits -- not ``Localizer.shading.shade``, which the renderer of
                 the rover view and the matcher's relighting use; orthorectified on the erroneous DTM
                 (points move by the height error x tan(emission)) with 5 cm of residual jitter
surface change   between the orbital image and the rover's visit: albedo changes (dust deposited or
                 removed over 5-30 % of the area), 0-3 dust-devil streaks, fresh rover tracks in 30 % of the
                 cases (always on ``tracks`` terrain)
rover view       heading error 0.5 deg, tilt error 0.1 deg, range scale error 0.4 %, a calibration
                 disparity offset 0.1 px, and a DEM whose error matches what the stereo pipeline measures
                 by range (0.05 m at 3 m to 0.21 m at 17.5 m, correlated, 2 % gross mismatches)
terrain          rocky, plains (low texture), dunes (repetitive ridges), ripples (repetitive texture),
                 tracks
prior            uniform over a disc of 0.95 R around the truth, or (15 % of the cases, one in each run
                 of 20) 1.1-1.5 R away so that the truth lies outside the search disc

Every case is distinct: its random stream is seeded by (split, sun set, terrain kind, index), so the
calibration split and the evaluation split share no case, and no two kinds share a geometry.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy import ndimage

from ..geometry import JEZERO_LATITUDE_TRUE_SCALE_DEG, easting_scale
from ..model import OrbitalMap, Orthomosaic
from ..shading import cast_shadow
from .orbital import sample_grid
from .rover import RoverView, render_rover
from .terrain import KINDS, World, _tracks, make_world

SPLITS = {"calibration": 1, "evaluation": 2}
SUN_SETS = {"nominal": 30.0, "hard": 180.0}
OUTSIDE_INDICES = (3, 10, 16)  # of every 20 cases: 15 % with the truth outside the disc


@dataclasses.dataclass(frozen=True)
class Realism:
    """The ranges each case draws from (uniform unless said otherwise)."""

    dtm_smoothing_m: float = 0.6
    dtm_error_rms_m: tuple[float, float] = (0.2, 0.5)
    dtm_error_corr_m: tuple[float, float] = (5.0, 20.0)
    dtm_artefacts_per_km2: float = 400.0
    dtm_artefact_height_m: tuple[float, float] = (0.5, 2.0)
    dtm_artefact_sigma_m: tuple[float, float] = (1.0, 3.5)
    dtm_seam_probability: float = 0.3
    dtm_seam_step_m: tuple[float, float] = (0.1, 0.4)
    dtm_holes: tuple[int, int] = (0, 3)
    dtm_hole_radius_m: tuple[float, float] = (3.0, 12.0)
    dtm_noise_m: float = 0.05
    registration_sigma_m: float = 0.15
    jitter_rms_m: float = 0.05                            # residual along-track pointing jitter
    jitter_corr_m: float = 30.0
    limb_weight: tuple[float, float] = (0.2, 0.8)        # lunar-Lambert L
    optical_depth: tuple[float, float] = (0.3, 1.2)
    emission_deg: tuple[float, float] = (0.0, 15.0)
    psf_sigma_px: tuple[float, float] = (0.6, 1.1)
    psf_anisotropy: tuple[float, float] = (0.8, 1.25)
    image_noise: tuple[float, float] = (0.005, 0.02)
    gamma: tuple[float, float] = (0.8, 1.25)
    change_area: tuple[float, float] = (0.05, 0.3)
    change_amplitude: tuple[float, float] = (0.05, 0.15)
    streaks: tuple[int, int] = (0, 3)
    streak_width_m: tuple[float, float] = (3.0, 15.0)
    streak_depth: tuple[float, float] = (0.05, 0.15)
    tracks_probability: float = 0.3
    rover_view: RoverView = RoverView(heading_error_deg=0.5, scale_error=0.004, tilt_error_deg=0.1,
                                      disparity_bias_px=0.1, stereo_dem_noise=True)
    prior_inside_fraction: float = 0.95
    prior_outside_fraction: tuple[float, float] = (1.1, 1.5)


@dataclasses.dataclass
class RealisticCase:
    kind: str
    split: str
    sun_set: str
    index: int
    orbital: OrbitalMap
    ortho: Orthomosaic
    truth: tuple[float, float]
    prior: tuple[float, float]
    map_sun: tuple[float, float]
    rover_sun: tuple[float, float]
    truth_inside: bool
    params: dict
    rover_world: World | None = None  # the surface at the rover's visit (for rendering a panorama of it)

    @property
    def sun_azimuth_difference_deg(self) -> float:
        d = abs(self.map_sun[0] - self.rover_sun[0]) % 360.0
        return min(d, 360.0 - d)

    @property
    def prior_distance_m(self) -> float:
        return math.hypot(self.prior[0] - self.truth[0], self.prior[1] - self.truth[1])


def case_entropy(split: str, sun_set: str, kind: str, index: int) -> list[int]:
    """The seed material of one case: every (split, set, kind, index) is its own stream."""
    return [17, SPLITS[split], list(SUN_SETS).index(sun_set), KINDS.index(kind), int(index)]


def make_realistic_case(kind: str, index: int, *, split: str = "evaluation", sun_set: str = "nominal",
                        search_radius_m: float = 30.0, realism: Realism = Realism()) -> RealisticCase:
    """One deterministic realistic case (see the module docstring)."""
    if kind not in KINDS:
        raise ValueError(f"unknown terrain kind {kind!r}; choose one of {', '.join(KINDS)}")
    entropy = case_entropy(split, sun_set, kind, index)
    rng = np.random.default_rng(entropy + [1])
    R = float(search_radius_m)
    view = realism.rover_view
    inside = index % 20 not in OUTSIDE_INDICES
    if inside:
        dist = realism.prior_inside_fraction * R * math.sqrt(rng.random())
    else:
        dist = R * rng.uniform(*realism.prior_outside_fraction)
    bearing = rng.uniform(0.0, 2 * math.pi)
    # World box in true metres around the truth: the search disc around the prior plus the template, and the
    # rover's own view around the truth.
    px, py = dist * math.cos(bearing), -dist * math.sin(bearing)  # prior offset (x east, y south)
    reach = R + view.max_range_m + 6.0
    own = view.half_size_m + 7.0
    x0, x1 = min(px - reach, -own), max(px + reach, own)
    y0, y1 = min(py - reach, -own), max(py + reach, own)
    w_m, h_m = math.ceil((x1 - x0) / 8.0) * 8.0, math.ceil((y1 - y0) / 8.0) * 8.0
    tx, ty = -x0 + rng.uniform(0, 2.0), -y0 + rng.uniform(0, 2.0)  # truth in world metres from the corner
    lat = float(rng.uniform(18.3, 18.6))
    k = easting_scale(lat, JEZERO_LATITUDE_TRUE_SCALE_DEG)
    origin = (4_354_000.0 + float(rng.integers(-5000, 5000)), 1_093_000.0 + float(rng.integers(-5000, 5000)))
    world = make_world(kind, entropy, size_m=(h_m, w_m), origin=origin, latitude_deg=lat, fast_rocks=True,
                       track_centre_m=(tx, ty))
    truth = (origin[0] + k * tx, origin[1] - ty)
    prior = (truth[0] + k * px, truth[1] - py)

    map_sun = (float(rng.uniform(235.0, 285.0)), float(rng.uniform(35.0, 55.0)))
    max_daz = SUN_SETS[sun_set]
    daz = float(rng.uniform(-max_daz, max_daz))
    low = 20.0 if max_daz > 30 else 30.0
    rover_sun = ((map_sun[0] + daz) % 360.0, float(rng.uniform(low, 60.0)))

    params: dict = {"prior_distance_fraction": dist / R, "latitude_deg": lat, "entropy": entropy}
    orbital = render_orbital_realistic(world, map_sun, rng, realism, params)
    rover_world = surface_change(world, rng, realism, params, (tx, ty))
    ortho = render_rover(rover_world, truth, sun=rover_sun, seed=int(rng.integers(1 << 31)), view=view,
                         latitude_true_scale_deg=JEZERO_LATITUDE_TRUE_SCALE_DEG)
    return RealisticCase(kind, split, sun_set, int(index), orbital, ortho, (float(truth[0]), float(truth[1])),
                         (float(prior[0]), float(prior[1])), map_sun, rover_sun, inside, params, rover_world)


# --- the orbital map -------------------------------------------------------------------------------------

def _unit_field(rng: np.random.Generator, shape: tuple[int, int], sigma_px: float) -> np.ndarray:
    """Gaussian random field with unit RMS and a correlation length of about 2 sigma.

    White noise filtered by a Gaussian in the frequency domain (the same as a wrapped Gaussian filter,
    but two FFTs whatever the width)."""
    fy = np.fft.fftfreq(shape[0])[:, None]
    fx = np.fft.rfftfreq(shape[1])[None, :]
    spec = np.fft.rfft2(rng.standard_normal(shape)) * np.exp(-2.0 * (math.pi * sigma_px) ** 2 * (fy * fy + fx * fx))
    f = np.fft.irfft2(spec, s=shape)
    f -= f.mean()
    return f / max(float(f.std()), 1e-12)


def orbital_radiance(dem: np.ndarray, albedo: np.ndarray, res_m: float, sun: tuple[float, float],
                     rng: np.random.Generator, realism: Realism, params: dict) -> np.ndarray:
    """Radiance seen from orbit: lunar-Lambert surface under a dusty atmosphere, soft shadows."""
    L = float(rng.uniform(*realism.limb_weight))
    tau = float(rng.uniform(*realism.optical_depth))
    e_ang = math.radians(rng.uniform(*realism.emission_deg))
    e_az = rng.uniform(0, 2 * math.pi)
    params.update(limb_weight=L, optical_depth=tau, emission_deg=math.degrees(e_ang), view_azimuth_rad=e_az)
    gr, gc = np.gradient(dem.astype(np.float64), res_m)
    gx, gy = gc, -gr
    norm = np.sqrt(1.0 + gx * gx + gy * gy)
    az, el = math.radians(sun[0]), math.radians(sun[1])
    s = (math.sin(az) * math.cos(el), math.cos(az) * math.cos(el), math.sin(el))
    v = (math.sin(e_az) * math.sin(e_ang), math.cos(e_az) * math.sin(e_ang), math.cos(e_ang))
    mu0 = np.clip((-gx * s[0] - gy * s[1] + s[2]) / norm, 0.0, None)
    mu = np.clip((-gx * v[0] - gy * v[1] + v[2]) / norm, 0.05, None)
    lunar_lambert = 2.0 * L * mu0 / (mu0 + mu + 1e-9) + (1.0 - L) * mu0
    shadow = cast_shadow(dem.astype(np.float64), res_m, sun).astype(np.float64)
    shadow = ndimage.gaussian_filter(shadow, 0.6)  # penumbra: the sun is not a point, shadows not binary
    direct = math.exp(-tau / max(math.sin(el), 0.1)) * lunar_lambert * (1.0 - shadow)
    sky = (0.04 + 0.25 * (1.0 - math.exp(-tau))) * (1.0 + 1.0 / norm) / 2.0
    radiance = albedo * (direct + sky)
    return radiance + 0.08 * tau * float(radiance.mean())  # haze: light scattered into the view


def render_orbital_realistic(world: World, sun: tuple[float, float], rng: np.random.Generator,
                             realism: Realism = Realism(), params: dict | None = None, *,
                             res_m: float = 0.25, dem_res_m: float = 1.0) -> OrbitalMap:
    """An orbital image and DTM of the world as the orbiter saw it (before the rover's visit)."""
    params = {} if params is None else params
    dem, albedo = world.orbital_surface()
    k = easting_scale(world.latitude_deg, JEZERO_LATITUDE_TRUE_SCALE_DEG)
    h_m, w_m = world.size_m
    shape = (int(h_m / res_m), int(w_m * k / res_m))
    radiance = orbital_radiance(dem, albedo, world.res_m, sun, rng, realism, params)
    psf = float(rng.uniform(*realism.psf_sigma_px))
    aniso = float(rng.uniform(*realism.psf_anisotropy))
    sig = np.array([psf * aniso, psf / aniso]) * res_m / world.res_m
    blurred = ndimage.gaussian_filter(radiance, sig, mode="nearest")
    # The DTM's own errors, drawn first: the orthoimage was orthorectified on this DTM.
    dshape = (int(np.ceil(shape[0] * res_m / dem_res_m)), int(np.ceil(shape[1] * res_m / dem_res_m)))
    dz = dtm_error(dshape, dem_res_m, rng, realism, params)
    img = _orthorectified(blurred, world.res_m, shape, res_m, k, dz, dem_res_m, rng, realism, params)
    noise = float(rng.uniform(*realism.image_noise))
    mean = float(img.mean())
    img = img + rng.normal(0.0, 1.0, img.shape) * noise * np.sqrt(np.maximum(img, 0) * mean)  # shot
    img = img + rng.normal(0.0, 0.3 * noise * mean, img.shape)  # read
    lo, hi = np.percentile(img, [0.02, 99.98])
    ten_bit = np.clip(np.rint((img - lo) / (hi - lo) * 1023), 0, 1023)
    gamma = float(rng.uniform(*realism.gamma))
    appearance = np.clip(np.rint(255 * (ten_bit / 1023) ** gamma), 0, 255).astype(np.uint8)
    params.update(psf_sigma_px=psf, image_noise=noise, gamma=gamma)

    # DTM: smoothed truth sampled with a registration error, plus its own errors
    reg = rng.normal(0.0, realism.registration_sigma_m, 2)  # (east, south) metres
    params["registration_error_m"] = [float(reg[0]), float(-reg[1])]  # as (east, north)
    z = sample_grid(dem, world.res_m, dshape, dem_res_m, k, realism.dtm_smoothing_m * dem_res_m,
                    offset_m=(float(reg[1]), float(reg[0])))
    z = z + dz
    holes = _holes(z.shape, dem_res_m, rng, realism)
    params["dtm_hole_fraction"] = float(holes.mean())
    z[holes] = np.nan
    return OrbitalMap(appearance, z, origin=world.origin, appearance_res_m=res_m, dem_res_m=dem_res_m,
                      latitude_true_scale_deg=JEZERO_LATITUDE_TRUE_SCALE_DEG, sun=sun)


def _orthorectified(radiance: np.ndarray, world_res: float, shape: tuple[int, int], res_m: float, k: float,
                    dz: np.ndarray, dem_res_m: float, rng: np.random.Generator, realism: Realism,
                    params: dict) -> np.ndarray:
    """Sample the (blurred) radiance on the map grid as an orthoimage made with an imperfect DTM.

    A DTM height error dz moves a ground point by dz tan(emission) along the view azimuth; pointing jitter
    that the orthorectification did not remove adds a smooth along-track warp."""
    e_ang = math.radians(params.get("emission_deg", 0.0))
    view_az = float(params.get("view_azimuth_rad", 0.0))
    rows = (np.arange(shape[0]) + 0.5) * res_m
    cols = (np.arange(shape[1]) + 0.5) * res_m / k
    rr, cc = np.meshgrid(rows, cols, indexing="ij")  # true metres (south, east) from the corner
    dz_up = ndimage.zoom(dz, (shape[0] / dz.shape[0], shape[1] / dz.shape[1]), order=1)[:shape[0], :shape[1]]
    shift = dz_up * math.tan(e_ang)
    jitter = realism.jitter_rms_m * _unit_field(rng, (shape[0] // 8 + 1, shape[1] // 8 + 1),
                                                realism.jitter_corr_m / 2 / (8 * res_m))
    jitter = ndimage.zoom(jitter, 8, order=1)[:shape[0], :shape[1]]
    de = shift * math.sin(view_az)
    dn = shift * math.cos(view_az) + jitter  # along-track (north-south orbit)
    params["orthoimage_shift_rms_m"] = float(np.sqrt(np.mean(de * de + dn * dn)))
    coords = [(rr + dn) / world_res - 0.5, (cc - de) / world_res - 0.5]
    return ndimage.map_coordinates(ndimage.gaussian_filter(radiance, 0.3 * res_m / world_res, mode="nearest"),
                                   coords, order=1, mode="nearest")


def dtm_error(shape: tuple[int, int], res_m: float, rng: np.random.Generator, realism: Realism,
              params: dict) -> np.ndarray:
    """Correlated error, artefact patches, perhaps a seam, and noise of a stereo DTM (metres)."""
    rms = float(rng.uniform(*realism.dtm_error_rms_m))
    corr = float(rng.uniform(*realism.dtm_error_corr_m))
    err = rms * _unit_field(rng, shape, corr / 2.0 / res_m)
    h, w = shape
    yy, xx = np.mgrid[0:h, 0:w] * res_m
    n_art = rng.poisson(realism.dtm_artefacts_per_km2 * h * w * res_m * res_m / 1e6)
    for _ in range(n_art):
        cy, cx = rng.uniform(0, h * res_m), rng.uniform(0, w * res_m)
        amp = rng.uniform(*realism.dtm_artefact_height_m) * rng.choice([-1.0, 1.0])
        sig = rng.uniform(*realism.dtm_artefact_sigma_m)
        err += amp * np.exp(-((yy - cy) ** 2 + (xx - cx) ** 2) / (2 * sig * sig))
    seam = rng.random() < realism.dtm_seam_probability
    if seam:
        ang = rng.uniform(0, math.pi)
        off = (xx - w * res_m / 2) * math.cos(ang) + (yy - h * res_m / 2) * math.sin(ang) - rng.uniform(-20, 20)
        step = rng.uniform(*realism.dtm_seam_step_m)
        err += step * np.clip(off / 2.0, -0.5, 0.5)  # a 2 m wide ramp between two strips of the mosaic
    err += rng.normal(0.0, realism.dtm_noise_m, shape)
    params.update(dtm_error_rms_m=rms, dtm_error_corr_m=corr, dtm_artefacts=int(n_art), dtm_seam=bool(seam))
    return err


def _holes(shape: tuple[int, int], res_m: float, rng: np.random.Generator, realism: Realism) -> np.ndarray:
    """Irregular no-data patches (stereo correlation failed: shadows, bland sand)."""
    h, w = shape
    yy, xx = np.mgrid[0:h, 0:w] * res_m
    holes = np.zeros(shape, bool)
    wobble = _unit_field(rng, shape, 2.0 / res_m)
    for _ in range(int(rng.integers(realism.dtm_holes[0], realism.dtm_holes[1] + 1))):
        cy, cx = rng.uniform(0, h * res_m), rng.uniform(0, w * res_m)
        rad = rng.uniform(*realism.dtm_hole_radius_m)
        holes |= np.hypot(yy - cy, xx - cx) < rad * (1.0 + 0.3 * wobble)
    return holes


# --- the surface at the rover's visit --------------------------------------------------------------------

def surface_change(world: World, rng: np.random.Generator, realism: Realism, params: dict,
                   truth_xy: tuple[float, float]) -> World:
    """The world as the rover sees it: the orbital-time surface plus what changed since."""
    dem = world.dem.astype(np.float32).copy()
    albedo = world.albedo.astype(np.float32).copy()
    shape, r = dem.shape, world.res_m
    # dust deposited or removed in patches (soft edges)
    area = float(rng.uniform(*realism.change_area))
    field = _unit_field(rng, shape, 6.0 / r)
    thresh = float(np.quantile(field, 1.0 - area))
    patch = np.clip((field - thresh) / 0.3, 0.0, 1.0)
    amp = float(rng.uniform(*realism.change_amplitude)) * rng.choice([-1.0, 1.0])
    albedo *= (1.0 + amp * patch).astype(np.float32)
    # dust-devil streaks: long, gently curving, darker bands
    yy, xx = np.mgrid[0:shape[0], 0:shape[1]] * r
    n_streaks = int(rng.integers(realism.streaks[0], realism.streaks[1] + 1))
    for _ in range(n_streaks):
        ang = rng.uniform(0, math.pi)
        cx, cy = truth_xy[0] + rng.uniform(-30, 30), truth_xy[1] + rng.uniform(-30, 30)
        across = (xx - cx) * math.sin(ang) - (yy - cy) * math.cos(ang)
        along = (xx - cx) * math.cos(ang) + (yy - cy) * math.sin(ang)
        across = across + 0.004 * along ** 2 * rng.uniform(-1, 1)
        width = rng.uniform(*realism.streak_width_m)
        depth = rng.uniform(*realism.streak_depth)
        albedo *= (1.0 - depth * np.exp(-(across / (width / 2)) ** 2)).astype(np.float32)
    # fresh rover tracks (the tracks kind has them already, through the rover's position)
    new_tracks = world.kind != "tracks" and rng.random() < realism.tracks_probability
    if new_tracks:
        _, depth_map = _tracks(rng, shape, r, truth_xy)
        dem -= (0.03 * depth_map).astype(np.float32)
        albedo *= (1.0 - 0.18 * depth_map).astype(np.float32)
    params.update(change_area=area, change_amplitude=float(amp), streaks=n_streaks,
                  fresh_tracks=bool(new_tracks or world.kind == "tracks"))
    return dataclasses.replace(world, dem=dem, albedo=np.clip(albedo, 0.03, 0.7).astype(np.float32),
                               dem_orbital=world.dem_orbital if world.dem_orbital is not None else world.dem,
                               albedo_orbital=world.albedo_orbital if world.albedo_orbital is not None
                               else world.albedo)


# --- a cache of generated cases (calibration runs match the same cases many times) -----------------------

def _cache_name(kind: str, index: int, split: str, sun_set: str, search_radius_m: float) -> str:
    return f"{split}-{sun_set}-{kind}-{int(index):04d}-r{search_radius_m:g}.npz"


def cached_case(kind: str, index: int, *, split: str, sun_set: str, search_radius_m: float = 30.0,
                cache_dir: str | None = None) -> RealisticCase:
    """``make_realistic_case``, stored in (and then read from) ``cache_dir`` when one is given."""
    import json
    import os
    from pathlib import Path
    if cache_dir is None:
        return make_realistic_case(kind, index, split=split, sun_set=sun_set, search_radius_m=search_radius_m)
    path = Path(cache_dir) / _cache_name(kind, index, split, sun_set, search_radius_m)
    if path.exists():
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            orbital = OrbitalMap(z["appearance"], z["dem"], origin=tuple(meta["origin"]),
                                 appearance_res_m=meta["appearance_res_m"], dem_res_m=meta["dem_res_m"],
                                 latitude_true_scale_deg=meta["latitude_true_scale_deg"], sun=tuple(meta["map_sun"]))
            ortho = Orthomosaic(z["ortho_appearance"], z["ortho_dem"], res_m=meta["ortho_res_m"],
                                dem_res_m=meta["ortho_dem_res_m"], latitude_deg=meta["ortho_latitude_deg"],
                                sun=tuple(meta["rover_sun"]))
        return RealisticCase(kind, split, sun_set, int(index), orbital, ortho, tuple(meta["truth"]),
                             tuple(meta["prior"]), tuple(meta["map_sun"]), tuple(meta["rover_sun"]),
                             meta["truth_inside"], meta["params"])
    case = make_realistic_case(kind, index, split=split, sun_set=sun_set, search_radius_m=search_radius_m)
    o, r = case.orbital, case.ortho
    meta = {"origin": list(o.origin), "appearance_res_m": o.appearance_res_m, "dem_res_m": o.dem_res_m,
            "latitude_true_scale_deg": o.latitude_true_scale_deg, "map_sun": list(case.map_sun),
            "rover_sun": list(case.rover_sun), "ortho_res_m": r.res_m, "ortho_dem_res_m": r.dem_res_m,
            "ortho_latitude_deg": r.latitude_deg, "truth": list(case.truth), "prior": list(case.prior),
            "truth_inside": case.truth_inside, "params": case.params}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    with open(tmp, "wb") as f:
        np.savez_compressed(f, appearance=o.appearance, dem=np.where(o.dem_valid, o.dem, np.nan).astype(np.float32),
                            ortho_appearance=r.appearance, ortho_dem=r.dem, meta=json.dumps(meta))
    os.replace(tmp, path)
    return case
