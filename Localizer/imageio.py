"""Read orbital rasters (GeoTIFF via tifffile, PNG, NumPy) and route polylines."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import imagecodecs
import numpy as np
import tifffile

from .errors import InputError


@dataclass
class Raster:
    data: np.ndarray
    origin: tuple[float, float] | None = None  # (easting, northing) of the top-left corner
    res_m: float | None = None
    nodata: float | None = None

    def valid(self) -> np.ndarray:
        ok = np.ones(self.data.shape, bool)
        if self.data.dtype.kind == "f":
            ok &= np.isfinite(self.data)
        if self.nodata is not None:
            ok &= self.data != self.nodata
        return ok


def read_raster(path: str | os.PathLike) -> Raster:
    """A single-band raster; GeoTIFF georeferencing (pixel scale + tie point) when present."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"raster not found: {path}")
    suffix = path.suffix.lower()
    try:
        if suffix in (".tif", ".tiff"):
            with tifffile.TiffFile(path) as tif:
                page = tif.pages[0]
                data = page.asarray()
                tags = page.tags
                origin = res = nodata = None
                if "ModelPixelScaleTag" in tags and "ModelTiepointTag" in tags:
                    sx, sy = tags["ModelPixelScaleTag"].value[:2]
                    tp = tags["ModelTiepointTag"].value
                    i, j, x, y = tp[0], tp[1], tp[3], tp[4]
                    if abs(sx - sy) > 1e-9 * max(sx, sy):
                        raise InputError(f"{path}: non-square pixels ({sx} x {sy}) are not supported")
                    res = float(sx)
                    origin = (float(x - i * sx), float(y + j * sy))
                if "GDAL_NODATA" in tags:
                    nodata = float(str(tags["GDAL_NODATA"].value).strip("\x00 "))
                return Raster(_single_band(path, data), origin, res, nodata)
        if suffix == ".png":
            return Raster(_single_band(path, np.asarray(imagecodecs.png_decode(path.read_bytes()))))
        if suffix == ".npy":
            return Raster(_single_band(path, np.load(path, allow_pickle=False)))
    except InputError:
        raise
    except Exception as e:  # codec libraries raise their own types on damaged files
        raise InputError(f"{path}: cannot read raster ({type(e).__name__}: {e})") from None
    raise InputError(f"{path}: unsupported raster type {suffix!r} (use .tif, .png or .npy)")


def _single_band(path: Path, a: np.ndarray) -> np.ndarray:
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if a.ndim != 2:
        raise InputError(f"{path}: expected a single-band image, got shape {a.shape}")
    return a


def read_route(path: str | os.PathLike) -> np.ndarray:
    """Route polyline (n, 2) of (easting, northing) from CSV/TXT, JSON or .npy."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"route file not found: {path}")
    try:
        if path.suffix.lower() == ".json":
            obj = json.loads(path.read_text())
            pts = obj["route"] if isinstance(obj, dict) else obj
            route = np.asarray(pts, dtype=np.float64)
        elif path.suffix.lower() == ".npy":
            route = np.load(path, allow_pickle=False).astype(np.float64)
        else:
            rows = []
            for line in path.read_text().splitlines():
                line = line.split("#")[0].strip()
                if line and not line[0].isalpha():
                    rows.append([float(v) for v in line.replace(",", " ").split()])
            route = np.asarray(rows, dtype=np.float64)
    except (ValueError, KeyError, TypeError, json.JSONDecodeError) as e:
        raise InputError(f"{path}: cannot parse the route ({e})") from None
    if route.ndim != 2 or route.shape[1] != 2 or len(route) < 1:
        raise InputError(f"{path}: the route must be a list of (easting, northing) points, got shape {route.shape}")
    if not np.isfinite(route).all():
        raise InputError(f"{path}: the route contains non-finite coordinates")
    return route
