"""Radiometric correction: radial polynomial flat field plus exposure normalisation.

The paper replaced tens of MB of flat-field images with "a radial polynomial model ... a few kilobytes".
Here the relative response of a camera is

    g(r) = 1 + a1 r^2 + a2 r^4 + a3 r^6,    r = |pixel - centre| / norm_radius_px

and a raw image is corrected to scene radiance (up to one global constant) by

    L = (DN - dark_dn) / (g(r) * exposure_s).

``fit_flat_field`` fits the coefficients (and optionally the centre) to flat images by linear least squares.
Run ``python -m Localizer.stereo.radiometry fit --out radiometry.json --left L*.png --right R*.png``.
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

RADIOMETRY_FORMAT = "navcam-radiometry/1"


@dataclass
class RadialFlatField:
    width: int
    height: int
    center: tuple[float, float]
    norm_radius_px: float
    coefficients: tuple[float, ...] = (0.0, 0.0, 0.0)
    dark_dn: float = 0.0

    def gain(self) -> np.ndarray:
        """Relative response g(r) at every pixel, float32 (H, W)."""
        y, x = np.mgrid[0:self.height, 0:self.width].astype(np.float32)
        r2 = ((x - self.center[0]) ** 2 + (y - self.center[1]) ** 2) / np.float32(self.norm_radius_px ** 2)
        g = np.ones_like(r2)
        p = np.ones_like(r2)
        for a in self.coefficients:
            p *= r2
            g += np.float32(a) * p
        return g

    def correct(self, raw: np.ndarray, exposure_s: float, gain: np.ndarray | None = None) -> np.ndarray:
        """Scene radiance (arbitrary global units) as float32."""
        g = self.gain() if gain is None else gain
        return (raw.astype(np.float32) - np.float32(self.dark_dn)) / (g * np.float32(exposure_s))

    def to_json(self) -> dict:
        return {"model": "radial_polynomial_r2", "width": self.width, "height": self.height,
                "center_px": list(self.center), "norm_radius_px": self.norm_radius_px,
                "coefficients": list(self.coefficients), "dark_dn": self.dark_dn}

    @classmethod
    def from_json(cls, d: dict) -> "RadialFlatField":
        if d.get("model") != "radial_polynomial_r2":
            raise ValueError(f"unknown flat-field model {d.get('model')!r}")
        return cls(int(d["width"]), int(d["height"]), tuple(map(float, d["center_px"])),
                   float(d["norm_radius_px"]), tuple(map(float, d["coefficients"])), float(d.get("dark_dn", 0.0)))


@dataclass
class RadiometricModel:
    """Flat-field models of the left and right cameras."""

    left: RadialFlatField
    right: RadialFlatField
    meta: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return {"format": RADIOMETRY_FORMAT, "left": self.left.to_json(), "right": self.right.to_json(),
                "meta": self.meta}

    @classmethod
    def from_json(cls, d: dict) -> "RadiometricModel":
        if d.get("format") != RADIOMETRY_FORMAT:
            raise ValueError(f"radiometry format must be {RADIOMETRY_FORMAT!r}, got {d.get('format')!r}")
        return cls(RadialFlatField.from_json(d["left"]), RadialFlatField.from_json(d["right"]),
                   dict(d.get("meta", {})))

    def save(self, path: str | Path) -> None:
        from .io import write_json_atomic
        write_json_atomic(path, self.to_json())

    @classmethod
    def load(cls, path: str | Path) -> "RadiometricModel":
        return cls.from_json(json.loads(Path(path).read_text()))


def identity_flat_field(width: int, height: int) -> RadialFlatField:
    return RadialFlatField(width, height, ((width - 1) / 2, (height - 1) / 2), _half_diagonal(width, height))


def _half_diagonal(width: int, height: int) -> float:
    return float(np.hypot(width, height) / 2.0)


def fit_flat_field(flats: list[np.ndarray], *, degree: int = 3, dark_dn: float = 0.0,
                   fit_center: bool = False, step: int = 4) -> RadialFlatField:
    """Fit g(r) to the mean of flat images of a uniform source.

    Linear least squares in r^2 for a fixed centre; with ``fit_center`` a small search around the image
    centre picks the centre with the lowest residual (optical centres sit within a few pixels of it).
    ``step`` subsamples pixels: the fit has only a handful of unknowns.
    """
    if not flats:
        raise ValueError("fit_flat_field needs at least one flat image")
    shape = flats[0].shape
    if any(f.shape != shape for f in flats):
        raise ValueError("flat images differ in size")
    h, w = shape
    mean = np.mean([f.astype(np.float64) for f in flats], axis=0) - dark_dn
    y, x = np.mgrid[0:h:step, 0:w:step].astype(np.float64)
    z = mean[::step, ::step].ravel()
    norm = _half_diagonal(w, h)
    base = ((w - 1) / 2.0, (h - 1) / 2.0)
    centres = [base]
    if fit_center:
        centres = [(base[0] + dx, base[1] + dy) for dx in np.arange(-8, 9, 2.0) for dy in np.arange(-8, 9, 2.0)]
    best = None
    for c in centres:
        r2 = (((x - c[0]) ** 2 + (y - c[1]) ** 2) / norm ** 2).ravel()
        A = np.stack([r2 ** k for k in range(degree + 1)], axis=1)
        coef, *_ = np.linalg.lstsq(A, z, rcond=None)
        resid = float(np.sum((A @ coef - z) ** 2))
        if best is None or resid < best[0]:
            best = (resid, c, coef)
    _, c, coef = best
    if coef[0] <= 0:
        raise ValueError("flat images are dark at the centre; cannot fit a flat field")
    return RadialFlatField(w, h, (float(c[0]), float(c[1])), norm,
                           tuple(float(a / coef[0]) for a in coef[1:]), float(dark_dn))


def normalise_exposures(radiances: list[np.ndarray], masks: list[np.ndarray] | None = None,
                        percentile: float = 99.5) -> tuple[list[np.ndarray], float]:
    """Scale corrected radiance images by one common factor into 0..255 (uint8) for stereo matching.

    One factor for the whole panorama keeps wedges and left/right consistent with one another, which is the
    point of the correction; the percentile keeps a few specular or saturated pixels from setting it.
    """
    vals = [r[m] if m is not None else r.ravel() for r, m in zip(radiances, masks or [None] * len(radiances))]
    sample = np.concatenate([v[:: max(1, v.size // 20000)] for v in vals if v.size])
    top = float(np.percentile(sample, percentile)) if sample.size else 1.0
    scale = 230.0 / top if top > 0 else 1.0
    return [np.clip(r * np.float32(scale), 0, 255).astype(np.uint8) for r in radiances], scale


def _cli(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m Localizer.stereo.radiometry",
                                 description="Fit the radial polynomial flat-field model from flat images.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    fit = sub.add_parser("fit", help="fit left/right flat-field models and write radiometry JSON")
    fit.add_argument("--left", nargs="+", required=True, help="flat images of the left camera")
    fit.add_argument("--right", nargs="+", required=True, help="flat images of the right camera")
    fit.add_argument("--dark-dn", type=float, default=0.0, help="dark level subtracted before fitting")
    fit.add_argument("--degree", type=int, default=3, help="number of r^2 terms")
    fit.add_argument("--fit-center", action="store_true", help="also search the optical centre")
    fit.add_argument("--out", required=True, help="output radiometry JSON")
    args = ap.parse_args(argv)
    from .io import InputError, read_image
    try:
        models = []
        for files in (args.left, args.right):
            flats = [read_image(f, what="flat image") for f in files]
            models.append(fit_flat_field(flats, degree=args.degree, dark_dn=args.dark_dn,
                                         fit_center=args.fit_center))
    except (InputError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    RadiometricModel(models[0], models[1], {"left_flats": len(args.left), "right_flats": len(args.right)}
                     ).save(args.out)
    print(f"wrote {args.out} ({Path(args.out).stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(_cli())
