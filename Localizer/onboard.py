"""The onboard localizer program: ``python -m Localizer localize INPUT.json --output RESULT.json``.

This is what the HBS co-processor runs in its sandbox. It reads only the files its input lists, computes
the orthomosaic from the NavCam panorama, matches it to the map package and writes one result file
(atomically: a temporary file beside it, then a rename). Exit status 0 on success, 2 with a message on
stderr for any bad input, 3 for an internal failure. No network, no other writes.

Input (paths relative to the input file; every "md5" given is checked)::

    {"format": "localizer-input/1",
     "map": {"file": "site.cmap", "md5": "..."},
     "panorama": {"file": "pano/panorama.json", "md5": "..."},   # or the panorama object inline
     "prior": {"easting": 4354012.3, "northing": 1093020.1},
     "search_radius_m": 30,
     "latitude_deg": 18.44,                                     # optional: easting scale correction
     "sun": {"azimuth_deg": 250, "elevation_deg": 40},          # optional: lets the matcher relight
     "options": {"method": "census", "match": {}, "pipeline": {}, "threads": 1}}

Result::

    {"format": "localizer-result/1", "status": "ok", "input_md5": "...",
     "position": {"easting": ..., "northing": ...}, "offset": {"easting": ..., "northing": ...},
     "quality": ..., "ambiguous": false, "uncertainty_m": ..., "method": "census", ...,
     "orthomosaic": {...coverage...}, "timings_s": {...}, "peak_memory_mb": ...,
     "md5": "<MD5 of the canonical JSON of all other fields>"}

The canonical form is ``json.dumps(doc_without_md5, sort_keys=True, separators=(",", ":"))`` in UTF-8;
``verify_result`` checks it.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import resource
import sys
import time
from pathlib import Path
from typing import Sequence

INPUT_FORMAT = "localizer-input/1"
RESULT_FORMAT = "localizer-result/1"
EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 3


def canonical_md5(doc: dict) -> str:
    """MD5 of a result document's canonical JSON, excluding its own "md5" field."""
    body = {k: v for k, v in doc.items() if k != "md5"}
    return hashlib.md5(json.dumps(body, sort_keys=True, separators=(",", ":")).encode("utf-8")).hexdigest()


def verify_result(doc: dict) -> bool:
    """True when a result document's "md5" matches its content."""
    return isinstance(doc, dict) and doc.get("md5") == canonical_md5(doc)


def write_input(path: str | Path, *, map_file: str | Path, panorama_file: str | Path,
                prior: tuple[float, float], search_radius_m: float = 30.0, latitude_deg: float | None = None,
                sun: tuple[float, float] | None = None, options: dict | None = None) -> Path:
    """Write an input file that lists the map and panorama (relative to it when possible) with checksums."""
    from .stereo.io import md5_file, write_json_atomic

    path = Path(path)
    base = path.parent.resolve()

    def ref(p: str | Path) -> dict:
        p = Path(p).resolve()
        try:
            name = str(p.relative_to(base))
        except ValueError:
            name = str(p)
        return {"file": name, "md5": md5_file(p)}

    doc: dict = {"format": INPUT_FORMAT, "map": ref(map_file), "panorama": ref(panorama_file),
                 "prior": {"easting": float(prior[0]), "northing": float(prior[1])},
                 "search_radius_m": float(search_radius_m), "options": options or {}}
    if latitude_deg is not None:
        doc["latitude_deg"] = float(latitude_deg)
    if sun is not None:
        doc["sun"] = {"azimuth_deg": float(sun[0]), "elevation_deg": float(sun[1])}
    write_json_atomic(path, doc)
    return path


def run(input_path: str | Path) -> dict:
    """Run the whole onboard pipeline on an input file; returns the result document (without writing it)."""
    import cv2

    from . import match
    from .errors import InputError as CoreInputError
    from .mappackage import load_map_package
    from .stereo.gridding import ring_coverage
    from .stereo.io import InputError, md5_file
    from .stereo.panorama import Panorama, _read_json
    from .stereo.pipeline import PipelineOptions, orthomosaic_from_panorama

    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    input_path = Path(input_path)
    doc = _read_json(input_path, "input file")
    if doc.get("format") != INPUT_FORMAT:
        raise InputError(f"input file format must be {INPUT_FORMAT!r}, got {doc.get('format')!r}")
    base = input_path.parent
    opts = doc.get("options") or {}
    if not isinstance(opts, dict):
        raise InputError("input 'options' must be an object")
    cv2.setNumThreads(int(opts.get("threads", 1)))

    t0 = time.perf_counter()
    map_ref = doc.get("map")
    if not isinstance(map_ref, dict) or "file" not in map_ref:
        raise InputError("input has no 'map' entry with a 'file'")
    map_path = base / map_ref["file"]
    if not map_path.is_file():
        raise InputError(f"map package not found: {map_path}")
    _check_md5(map_path, map_ref.get("md5"), "map package")
    orbital = load_map_package(map_path)
    timings["load_map"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    pano_ref = doc.get("panorama")
    if isinstance(pano_ref, dict) and "file" in pano_ref and "format" not in pano_ref:
        pano_path = base / pano_ref["file"]
        if not pano_path.is_file():
            raise InputError(f"panorama file not found: {pano_path}")
        _check_md5(pano_path, pano_ref.get("md5"), "panorama file")
        panorama = Panorama.load(pano_path)
    elif isinstance(pano_ref, dict):
        panorama = Panorama.from_json(pano_ref, base)
    else:
        raise InputError("input has no 'panorama' entry")
    timings["load_images"] = time.perf_counter() - t0

    prior = _prior(doc.get("prior"))
    e_min, e_max, n_min, n_max = orbital.bounds()
    if not (e_min <= prior[0] <= e_max and n_min <= prior[1] <= n_max):
        raise InputError(f"prior position ({prior[0]:.2f}, {prior[1]:.2f}) lies outside the map "
                         f"(easting {e_min:.2f}..{e_max:.2f}, northing {n_min:.2f}..{n_max:.2f})")
    radius = _number(doc.get("search_radius_m", 30.0), "search_radius_m", positive=True)
    latitude = doc.get("latitude_deg")
    latitude = None if latitude is None else _number(latitude, "latitude_deg")
    sun = doc.get("sun")
    if sun is not None:
        if not isinstance(sun, dict):
            raise InputError("input 'sun' must be an object with azimuth_deg and elevation_deg")
        sun = (_number(sun.get("azimuth_deg"), "sun.azimuth_deg"),
               _number(sun.get("elevation_deg"), "sun.elevation_deg"))

    try:
        popts = PipelineOptions.from_json(opts.get("pipeline", {}) or {})
    except TypeError as exc:
        raise InputError(f"unknown pipeline option: {exc}") from exc
    stage: dict[str, float] = {}
    ortho = orthomosaic_from_panorama(panorama, popts, timings=stage, latitude_deg=latitude, sun=sun)
    timings.update(stage)

    t0 = time.perf_counter()
    method = str(opts.get("method", "census"))
    mopts = opts.get("match", {}) or {}
    if not isinstance(mopts, dict):
        raise InputError("input 'options.match' must be an object")
    try:
        res = match(orbital, ortho, prior=prior, search_radius_m=radius, method=method, **mopts)
    except TypeError as exc:
        raise CoreInputError(f"bad match option: {exc}") from exc
    timings["match"] = time.perf_counter() - t0
    timings["total"] = time.perf_counter() - t_start

    bands = [(1.5, 5.0), (5.0, 10.0), (10.0, 15.0), (15.0, 20.0), (1.5, 20.0)]
    out = {
        "format": RESULT_FORMAT,
        "status": "ok",
        "input_md5": md5_file(input_path),
        "position": {"easting": res.easting, "northing": res.northing},
        "offset": {"easting": res.offset[0], "northing": res.offset[1]},
        "prior": {"easting": prior[0], "northing": prior[1]},
        "quality": res.quality,
        "ambiguous": bool(res.ambiguous),
        "uncertainty_m": res.uncertainty_m,
        "method": res.method,
        "search_radius_m": radius,
        "match": {k: v for k, v in res.to_dict().items()
                  if k in ("best_score", "second_score", "peak_width_m", "dem_used", "easting_scale", "weights")},
        "orthomosaic": {"appearance_coverage": ring_coverage(ortho.appearance_valid, ortho.res_m, bands),
                        "wedges": len(panorama.wedges),
                        "shape": list(ortho.appearance.shape), "res_m": ortho.res_m},
        "timings_s": {k: round(v, 4) for k, v in timings.items()},
        "peak_memory_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1),
    }
    out = _json_safe(out)
    out["md5"] = canonical_md5(out)
    return out


def _check_md5(path: Path, md5: str | None, what: str) -> None:
    from .stereo.io import InputError, md5_file
    if md5 is None:
        return
    actual = md5_file(path)
    if actual.lower() != str(md5).lower():
        raise InputError(f"{what} checksum mismatch: {path} has MD5 {actual}, input lists {md5}")


def _number(v, name: str, positive: bool = False) -> float:
    from .stereo.io import InputError
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise InputError(f"input {name} must be a number, got {v!r}") from None
    if not math.isfinite(x) or (positive and x <= 0):
        raise InputError(f"input {name} must be finite{' and positive' if positive else ''}, got {v!r}")
    return x


def _prior(p) -> tuple[float, float]:
    from .stereo.io import InputError
    if isinstance(p, dict):
        return _number(p.get("easting"), "prior.easting"), _number(p.get("northing"), "prior.northing")
    if isinstance(p, (list, tuple)) and len(p) == 2:
        return _number(p[0], "prior[0]"), _number(p[1], "prior[1]")
    raise InputError("input 'prior' must be {\"easting\": E, \"northing\": N}")


def _json_safe(v):
    """NaN/inf -> None and numpy scalars -> Python, so the JSON is strict and its checksum reproducible."""
    if isinstance(v, dict):
        return {str(k): _json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_safe(x) for x in v]
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def main(argv: Sequence[str] | None = None) -> int:
    from .errors import LocalizerError
    from .stereo.io import write_json_atomic

    ap = argparse.ArgumentParser(prog="python -m Localizer localize",
                                 description="Onboard global localization from a NavCam panorama and a map package.")
    ap.add_argument("input", help="input JSON (localizer-input/1)")
    ap.add_argument("--output", "-o", required=True, help="result JSON to write")
    args = ap.parse_args(list(argv) if argv is not None else None)
    try:
        result = run(args.input)
    except LocalizerError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError:
        print("error: out of memory", file=sys.stderr)
        return EXIT_INTERNAL
    except Exception as exc:  # the sandbox launcher needs a status, not a traceback, to decide what to do
        print(f"error: internal failure: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_INTERNAL
    write_json_atomic(args.output, result)
    t = result["timings_s"].get("total")
    print(f"localized at ({result['position']['easting']:.2f}, {result['position']['northing']:.2f}) "
          f"quality {result['quality']:.3f}{' AMBIGUOUS' if result['ambiguous'] else ''} in {t:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
