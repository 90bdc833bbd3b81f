"""A NavCam stereo panorama: camera model, rover attitude and 3-5 wedges of left/right images.

On disk it is one JSON file next to its images (16-bit PNG, 12-bit data), so an operator can read it::

    {"format": "navcam-panorama/1",
     "camera_model": {"file": "camera.json", "md5": "..."},       # or the camera JSON inline
     "radiometry": {"file": "radiometry.json"},                    # optional flat-field model
     "attitude": {"heading_deg": 31.0, "pitch_deg": 1.2, "roll_deg": -0.4},
     "wedges": [{"pan_deg": 0, "tilt_deg": -25,
                 "left":  {"file": "w0_left.png",  "exposure_s": 0.0112, "md5": "..."},
                 "right": {"file": "w0_right.png", "exposure_s": 0.0109, "md5": "..."}}, ...]}

Paths are relative to the JSON file. An "md5" entry is optional; when present it is checked.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .camera import StereoRig
from .geometry import Attitude
from ..untrusted import InputFolder, md5_hex, number, obj, parse_json, read_regular_file, short
from .io import (MAX_IMAGE_BYTES, InputError, check_md5, decode_image, md5_file, write_image_atomic,
                 write_json_atomic)
from .radiometry import RadiometricModel

PANORAMA_FORMAT = "navcam-panorama/1"
MIN_WEDGES, MAX_WEDGES = 1, 8


@dataclass
class Wedge:
    pan_deg: float
    tilt_deg: float
    left: np.ndarray
    right: np.ndarray
    exposure_left_s: float = 1.0
    exposure_right_s: float = 1.0


@dataclass
class Panorama:
    rig: StereoRig
    attitude: Attitude
    wedges: list[Wedge]
    radiometry: RadiometricModel | None = None
    meta: dict = field(default_factory=dict)

    def save(self, directory: str | Path, name: str = "panorama.json", image_ext: str = ".png") -> Path:
        """Write the JSON, camera model, radiometric model and images (each atomically) into a directory."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        self.rig.save(d / "camera.json")
        doc: dict = {"format": PANORAMA_FORMAT,
                     "camera_model": {"file": "camera.json", "md5": md5_file(d / "camera.json")},
                     "attitude": self.attitude.to_json(), "wedges": []}
        if self.radiometry is not None:
            self.radiometry.save(d / "radiometry.json")
            doc["radiometry"] = {"file": "radiometry.json", "md5": md5_file(d / "radiometry.json")}
        for i, w in enumerate(self.wedges):
            entry: dict = {"pan_deg": w.pan_deg, "tilt_deg": w.tilt_deg}
            for side, img, exp in (("left", w.left, w.exposure_left_s), ("right", w.right, w.exposure_right_s)):
                fname = f"w{i}_{side}{image_ext}"
                # JPEG-XL declares the camera's bits per sample (12 for the NavCam), not 16.
                write_image_atomic(d / fname, img,
                                   bits=self.rig.bits if img.dtype == np.uint16 else None)
                entry[side] = {"file": fname, "exposure_s": exp, "md5": md5_file(d / fname)}
            doc["wedges"].append(entry)
        if self.meta:
            doc["meta"] = self.meta
        write_json_atomic(d / name, doc)
        return d / name

    @classmethod
    def load(cls, path: str | Path, *, verify_md5: bool = True, folder: InputFolder | None = None,
             md5: str | None = None, what: str = "panorama file") -> "Panorama":
        """Read a panorama JSON and everything it lists.

        Every file it names is read through ``folder`` (default: the panorama's own folder), so no name can
        lead outside it; ``md5`` (if given) is checked against the JSON file's bytes.
        """
        path = Path(path)
        folder = folder or InputFolder(path.parent)
        data = read_regular_file(path, what, max_bytes=MAX_JSON_BYTES, shown=path.name)
        check_md5(data, md5, what, str(path.name))
        return cls.from_json(parse_json(data, f"{what} {path.name}"), path.parent, verify_md5=verify_md5,
                             folder=folder)

    @classmethod
    def from_json(cls, doc: dict, base: Path, *, verify_md5: bool = True,
                  folder: InputFolder | None = None) -> "Panorama":
        """A panorama from its JSON document; file names are relative to ``base``, inside ``folder``."""
        folder = folder or InputFolder(base)
        base = Path(base).resolve()
        doc = obj(doc, "panorama")
        if doc.get("format") != PANORAMA_FORMAT:
            raise InputError(f"panorama format must be {PANORAMA_FORMAT!r}, got {short(doc.get('format'))}")
        rig = _load_referenced(doc.get("camera_model"), base, folder, "camera model", "panorama camera_model",
                               StereoRig.from_json, verify_md5)
        radiometry = None
        if doc.get("radiometry") is not None:
            radiometry = _load_referenced(doc["radiometry"], base, folder, "radiometric model",
                                          "panorama radiometry", RadiometricModel.from_json, verify_md5)
            _check_radiometry(radiometry, rig)
        if "attitude" not in doc:
            raise InputError("panorama needs an 'attitude' with numeric heading_deg, pitch_deg, roll_deg")
        try:
            attitude = Attitude.from_json(doc["attitude"])
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise InputError(f"panorama attitude: {exc}") from None
        wedges_doc = doc.get("wedges")
        if not isinstance(wedges_doc, list) or not MIN_WEDGES <= len(wedges_doc) <= MAX_WEDGES:
            raise InputError(f"panorama must list {MIN_WEDGES}-{MAX_WEDGES} wedges")
        meta = doc.get("meta", {})
        if not isinstance(meta, dict):
            raise InputError(f"panorama meta must be an object, got {short(meta)}")
        # The camera's MD5 of each image's pixels (meta.pixels_md5, written by the NavCam): a
        # compressed image must decode to exactly what was taken.
        pixels_md5 = meta.get("pixels_md5") if isinstance(meta.get("pixels_md5"), dict) else {}
        # Check every wedge's entries before reading any image: a bad value fails fast.
        entries = []
        for i, w in enumerate(wedges_doc):
            w = obj(w, f"panorama wedges[{i}]")
            if "pan_deg" not in w or "tilt_deg" not in w:
                raise InputError(f"wedge {i} needs numeric pan_deg and tilt_deg")
            pan = number(w["pan_deg"], f"panorama wedges[{i}].pan_deg", lo=-720.0, hi=720.0)
            tilt = number(w["tilt_deg"], f"panorama wedges[{i}].tilt_deg", lo=-90.0, hi=90.0)
            sides = []
            for side in ("left", "right"):
                ref = w.get(side)
                if not isinstance(ref, dict) or "file" not in ref:
                    raise InputError(f"wedge {i} has no {side} image entry")
                field = f"panorama wedges[{i}].{side}"
                exp = number(ref.get("exposure_s", 1.0), f"{field}.exposure_s", lo=0.0, hi=1000.0, lo_open=True)
                sides.append((ref["file"], md5_hex(ref.get("md5"), f"{field}.md5"), exp))
            entries.append((pan, tilt, sides))
        wedges = []
        for i, (pan, tilt, sides) in enumerate(entries):
            imgs, exps = [], []
            for (name, md5, exp), side, cam in zip(sides, ("left", "right"), (rig.left, rig.right)):
                what = f"wedge {i} {side} image"
                _, data = folder.read(name, f"panorama wedges[{i}].{side}.file", max_bytes=MAX_IMAGE_BYTES,
                                      relative_to=base)
                if verify_md5:
                    check_md5(data, md5, what, short(name))
                imgs.append(decode_image(data, shape=(cam.height, cam.width), what=what, shown=short(name)))
                if verify_md5:
                    _check_pixels(imgs[-1], pixels_md5.get(name), what)
                exps.append(exp)
            wedges.append(Wedge(pan, tilt, imgs[0], imgs[1], exps[0], exps[1]))
        return cls(rig, attitude, wedges, radiometry, dict(meta))


MAX_JSON_BYTES = 1 << 20


def _check_radiometry(model: RadiometricModel, rig: StereoRig) -> None:
    for f, cam, side in ((model.left, rig.left, "left"), (model.right, rig.right, "right")):
        if (f.width, f.height) != (cam.width, cam.height):
            raise InputError(f"radiometric model of the {side} camera is {f.width}x{f.height}, "
                             f"camera is {cam.width}x{cam.height}")
        try:
            f.check_gain(f.gain(), f"radiometric model {side}")
        except ValueError as exc:
            raise InputError(str(exc)) from None


def _check_pixels(image: np.ndarray, expected, what: str) -> None:
    if expected is None:
        return
    import hashlib
    actual = hashlib.md5(np.ascontiguousarray(image, dtype="<u2").tobytes()).hexdigest()
    if actual != str(expected).lower():
        raise InputError(f"{what} does not decode to the pixels taken: pixel MD5 {actual}, "
                         f"the panorama lists {expected}")


def _read_json(path: Path, what: str) -> dict:
    """A JSON object from a regular file of at most 1 MiB (strict JSON; see Localizer.untrusted)."""
    data = read_regular_file(path, what, max_bytes=MAX_JSON_BYTES, shown=str(path))
    return parse_json(data, f"{what} {path}")


def _load_referenced(ref, base: Path, folder: InputFolder, what: str, field: str, parse, verify_md5: bool):
    """A model given inline, or as {"file": ..., "md5": ...} relative to ``base`` inside ``folder``."""
    if not isinstance(ref, dict):
        raise InputError(f"panorama has no {what}")
    if "file" in ref:
        md5 = md5_hex(ref.get("md5"), f"{field}.md5")
        _, data = folder.read(ref["file"], f"{field}.file", max_bytes=MAX_JSON_BYTES, relative_to=base)
        if verify_md5:
            check_md5(data, md5, what, short(ref["file"]))
        ref = parse_json(data, what)
    try:
        return parse(ref)
    except (ValueError, KeyError, TypeError) as exc:
        raise InputError(f"{what} is malformed: {exc}") from None
