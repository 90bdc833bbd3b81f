"""File helpers: atomic writes, MD5 checksums and validated image reads."""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import cv2
import numpy as np


from ..errors import InputError as _CoreInputError
from ..imageheader import HeaderError, png_header
from ..untrusted import read_regular_file
from . import jxl


class InputError(_CoreInputError):
    """A bad input file: missing, corrupt, wrong size or failing its checksum. The message names it."""


def md5_file(path: str | Path) -> str:
    h = hashlib.md5()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def write_bytes_atomic(path: str | Path, data: bytes, *, make_parents: bool = True) -> None:
    """Write via a temporary file in the same directory and os.replace, so readers never see half a file.

    ``make_parents=False`` (the onboard program) creates nothing but the file itself."""
    path = Path(path)
    if make_parents:
        path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def write_json_atomic(path: str | Path, obj: dict, *, make_parents: bool = True) -> None:
    write_bytes_atomic(path, (json.dumps(obj, indent=2, sort_keys=False) + "\n").encode(), make_parents=make_parents)


def write_image_atomic(path: str | Path, image: np.ndarray, bits: int | None = None) -> None:
    """Write a uint8/uint16 image; the codec follows the extension (.png, .tif, .pgm; .jxl is
    lossless JPEG-XL through imagecodecs, declaring `bits` per sample when given)."""
    ext = Path(path).suffix.lower()
    if ext == ".jxl":
        write_bytes_atomic(path, jxl.encode(image, bits=bits))
        return
    ok, buf = cv2.imencode(ext, image)
    if not ok:
        raise OSError(f"cannot encode image as {ext}: {path}")
    write_bytes_atomic(path, buf.tobytes())


# Largest image the pipeline accepts (pixels per side and in all): NavCam-like 4:3 frames up to 2048 x 1536.
MAX_IMAGE_SIDE = 4096
MAX_IMAGE_PIXELS = 2048 * 1536
MAX_IMAGE_BYTES = 32 << 20


def decode_image(data: bytes, *, shape: tuple[int, int] | None = None, what: str = "image",
                 shown: str = "") -> np.ndarray:
    """Decode a monochrome 8/16-bit PNG after checking its header (size, channels) against ``shape``.

    The header is read first, so a small file that declares a huge image is refused without decoding it.
    """
    where = f": {shown}" if shown else ""
    if data.startswith(jxl.SIGNATURE) or data.startswith(jxl.CONTAINER):
        return _decode_jxl(data, shape, what, where)
    try:
        head = png_header(data)
    except HeaderError as exc:
        raise InputError(f"{what} is corrupt or not a readable image ({exc}){where}") from None
    if head.channels != 1:
        raise InputError(f"{what} must be a single-channel (monochrome) image, got {head.channels} channels{where}")
    if head.bit_depth not in (8, 16):
        raise InputError(f"{what} must be 8 or 16 bits per pixel, got {head.bit_depth}{where}")
    if shape is not None and (head.height, head.width) != tuple(shape):
        raise InputError(f"{what} has the wrong size{where} is {head.width}x{head.height}, "
                         f"camera model expects {shape[1]}x{shape[0]}")
    if head.width > MAX_IMAGE_SIDE or head.height > MAX_IMAGE_SIDE or head.width * head.height > MAX_IMAGE_PIXELS:
        raise InputError(f"{what} of {head.width}x{head.height} pixels is larger than the "
                         f"{MAX_IMAGE_PIXELS} pixels allowed{where}")
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise InputError(f"{what} is corrupt or not a readable image{where}")
    if img.ndim != 2:
        raise InputError(f"{what} must be a single-channel (monochrome) image, got shape {img.shape}{where}")
    if img.dtype not in (np.uint8, np.uint16):
        raise InputError(f"{what} must be 8 or 16 bits per pixel, got {img.dtype}{where}")
    if img.shape != (head.height, head.width):
        raise InputError(f"{what} decoded to {img.shape[1]}x{img.shape[0]}, its header says "
                         f"{head.width}x{head.height}{where}")
    return img


def _decode_jxl(data: bytes, shape: tuple[int, int] | None, what: str, where: str) -> np.ndarray:
    """A lossless JPEG-XL image (the NavCam's), its size read from the header and checked
    before anything is decoded."""
    try:
        width, height = jxl.image_size(data)
    except jxl.JxlHeaderError as exc:
        raise InputError(f"{what} is corrupt or not a readable image ({exc}){where}") from None
    if shape is not None and (height, width) != tuple(shape):
        raise InputError(f"{what} has the wrong size{where} is {width}x{height}, "
                         f"camera model expects {shape[1]}x{shape[0]}")
    if width > MAX_IMAGE_SIDE or height > MAX_IMAGE_SIDE or width * height > MAX_IMAGE_PIXELS:
        raise InputError(f"{what} of {width}x{height} pixels is larger than the "
                         f"{MAX_IMAGE_PIXELS} pixels allowed{where}")
    try:
        img = jxl.decode(data)
    except Exception:  # noqa: BLE001 - imagecodecs raises its own error types for bad data
        raise InputError(f"{what} is corrupt or not a readable image{where}") from None
    if img.ndim != 2:
        raise InputError(f"{what} must be a single-channel (monochrome) image, got shape {img.shape}{where}")
    if img.dtype not in (np.uint8, np.uint16):
        raise InputError(f"{what} must be 8 or 16 bits per pixel, got {img.dtype}{where}")
    if img.shape != (height, width):
        raise InputError(f"{what} decoded to {img.shape[1]}x{img.shape[0]}, its header says "
                         f"{width}x{height}{where}")
    return img


def check_md5(data: bytes, md5: str | None, what: str, shown: str) -> None:
    if md5 is None:
        return
    actual = hashlib.md5(data).hexdigest()
    if actual != str(md5).lower():
        raise InputError(f"{what} checksum mismatch: {shown} has MD5 {actual}, input lists {md5}")


def read_image(path: str | Path, *, shape: tuple[int, int] | None = None, md5: str | None = None,
               what: str = "image") -> np.ndarray:
    """Read a monochrome uint8/uint16 PNG or JPEG-XL image, checking existence, checksum, header size
    and decodability."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{what} not found: {path}")
    data = read_regular_file(path, what, max_bytes=MAX_IMAGE_BYTES)
    check_md5(data, md5, what, str(path))
    return decode_image(data, shape=shape, what=what, shown=str(path))
