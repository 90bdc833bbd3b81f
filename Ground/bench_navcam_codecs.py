"""Every lossless coder imagecodecs offers for the NavCam's 12-bit greyscale images (held in
uint16), measured on the same images: bytes, encode and decode CPU seconds (one thread where the
coder has the option), and a check that every image decodes to exactly its pixels. Also the
noise floor: the entropy of the sensor model's shot and read noise, which no lossless coder can
go below, and a few ways of laying out the stereo pair for the chosen coder.

Used by Ground/bench_navcam (the figures are in BENCHMARKS.md). A coder that cannot take this
data (WebP lossless and QOI are 8-bit only) is listed in `NOT_APPLICABLE` with the reason.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

NOT_APPLICABLE = {
    "webp": "WebP lossless holds 8 bits a sample",
    "qoi": "QOI holds 8-bit RGB(A)",
    "brunsli, jpegxs, heif, jetraw, mozjpeg": "not built into this imagecodecs",
}


@dataclass(frozen=True)
class Coder:
    name: str
    encode: Callable[[np.ndarray], bytes]
    decode: Callable[[bytes, tuple[int, int]], np.ndarray]
    note: str = ""


def _jxl(effort: int, bits: int | None) -> Coder:
    import imagecodecs as ic
    label = f"jpegxl_e{effort}" + ("_12bit" if bits else "_16bit")
    note = "12 bits declared (bare codestream)" if bits else "16-bit container (as before)"
    return Coder(label, lambda a: ic.jpegxl_encode(a, lossless=True, effort=effort,
                                                   bitspersample=bits, numthreads=1),
                 lambda d, shape: ic.jpegxl_decode(d), note)


def _aec(block: int, rsi: int) -> Coder:
    import imagecodecs as ic
    flags = ic.AEC.FLAG.DATA_PREPROCESS
    return Coder(f"aec_b{block}_r{rsi}",
                 lambda a: ic.aec_encode(a, bitspersample=12, flags=flags, blocksize=block, rsi=rsi),
                 lambda d, shape: np.frombuffer(
                     ic.aec_decode(d, bitspersample=12, flags=flags, blocksize=block, rsi=rsi),
                     "<u2").reshape(shape), "CCSDS 121.0 (libaec), 12 bits")


def _png(name: str) -> Coder:
    import imagecodecs as ic
    return Coder(f"png9_{name.lower()}",
                 lambda a: ic.png_encode(a, level=9, filter=getattr(ic.PNG.FILTER, name)),
                 lambda d, shape: ic.png_decode(d), f"zlib level 9, filter {name}")


def coders(quick: bool = False) -> list[Coder]:
    """The coders measured (quick: the chosen one, its neighbours and one of each family)."""
    import imagecodecs as ic
    efforts = (3, 6, 7) if quick else tuple(range(1, 10))
    out = [_jxl(e, 12) for e in efforts] + [_jxl(3, None)]
    out += [
        Coder("jpegls", lambda a: ic.jpegls_encode(a), lambda d, shape: ic.jpegls_decode(d),
              "CharLS; the binding writes P=16 (no bits option)"),
        Coder("jpeg2k", lambda a: ic.jpeg2k_encode(a, level=0, reversible=True, bitspersample=12,
                                                   codecformat="J2K", numthreads=1),
              lambda d, shape: ic.jpeg2k_decode(d), "OpenJPEG, 5/3 reversible, 12 bits"),
        Coder("htj2k", lambda a: ic.htj2k_encode(a, reversible=True),
              lambda d, shape: ic.htj2k_decode(d), "OpenJPH, reversible"),
        Coder("lerc", lambda a: ic.lerc_encode(a, level=0.0), lambda d, shape: ic.lerc_decode(d),
              "max error 0"),
    ]
    if quick:
        return out + [_png("ALL")]
    out += [_png(name) for name in ("NONE", "SUB", "UP", "AVG", "PAETH", "ALL")]
    out += [
        Coder("lerc_zstd19", lambda a: ic.lerc_encode(a, level=0.0, compression="zstd",
                                                      compressionargs={"level": 19}),
              lambda d, shape: ic.lerc_decode(d), "max error 0, then zstd 19"),
        Coder("avif", lambda a: ic.avif_encode(a, level=100, bitspersample=12, speed=6,
                                               numthreads=1),
              lambda d, shape: ic.avif_decode(d), "libavif/aom lossless, 12 bits"),
        Coder("jpegxr", lambda a: ic.jpegxr_encode(a, level=1.0),
              lambda d, shape: ic.jpegxr_decode(d), "jxrlib lossless"),
        Coder("ljpeg", lambda a: ic.ljpeg_encode(a, bitspersample=12),
              lambda d, shape: ic.ljpeg_decode(d), "lossless JPEG (liblj92), 12 bits"),
        Coder("jpeg_sof3", lambda a: ic.jpeg8_encode(a, lossless=True, predictor=7,
                                                     bitspersample=12),
              lambda d, shape: ic.jpeg8_decode(d), "libjpeg-turbo lossless, predictor 7"),
        _aec(16, 128), _aec(32, 128), _aec(64, 4096),
    ]
    return out


def measure(coder: Coder, images: list[np.ndarray]) -> dict:
    """Bytes, CPU seconds and the lossless check of one coder over the images."""
    start = time.process_time()
    data = [bytes(coder.encode(image)) for image in images]
    encode_s = time.process_time() - start
    start = time.process_time()
    decoded = [coder.decode(d, image.shape) for d, image in zip(data, images)]
    decode_s = time.process_time() - start
    lossless = all(out.dtype == image.dtype and out.shape == image.shape
                   and np.array_equal(out, image) for out, image in zip(decoded, images))
    size = sum(map(len, data))
    pixels = sum(image.size for image in images)
    return {"codec": coder.name, "note": coder.note, "bytes": size,
            "bits_per_pixel": round(8 * size / pixels, 4), "encode_cpu_s": round(encode_s, 2),
            "decode_cpu_s": round(decode_s, 2), "lossless": lossless}


def measure_all(images: list[np.ndarray], quick: bool = False) -> list[dict]:
    rows = []
    for coder in coders(quick):
        try:
            rows.append(measure(coder, images))
        except Exception as error:  # noqa: BLE001 - a coder that fails is reported, not fatal
            rows.append({"codec": coder.name, "note": coder.note,
                         "error": f"{type(error).__name__}: {error}"[:200]})
    return rows


def noise_floor_bits(images: list[np.ndarray], sensor) -> float:
    """Bits a pixel that the sensor noise alone costs any lossless coder: the mean entropy of a
    quantised Gaussian of the model's sigma (shot noise of the signal plus read noise, both
    divided by the binning) at each pixel. The signal is taken from the pixel itself (its noise
    averages out over an image)."""
    b = float(max(1, sensor.binning))
    total, count = 0.0, 0
    for image in images:
        signal = np.maximum(image.astype(np.float64) - sensor.dark_dn, 0.0)
        sigma = np.sqrt(signal / (sensor.electrons_per_dn * b * b) + (sensor.read_noise_dn / b) ** 2)
        # Differential entropy of N(0, sigma) in DN steps; below ~0.3 DN it is no longer a
        # good model of the quantised noise, and such pixels do not occur here.
        total += float(np.sum(np.log2(np.maximum(sigma, 0.3) * np.sqrt(2 * np.pi * np.e))))
        count += image.size
    return total / count


def stereo_layouts(lefts: list[np.ndarray], rights: list[np.ndarray], effort: int,
                   bits: int) -> list[dict]:
    """The chosen coder over other arrangements of the same panorama (the HBS would invert each
    exactly): each image alone (as stored), each pair stacked, each pair as two channels of one
    image, the right image as its difference from the left (mod 2^bits), all stacked."""
    import imagecodecs as ic

    def size(arrays) -> tuple[int, float]:
        start = time.process_time()
        total = 0
        for array in arrays:
            data = ic.jpegxl_encode(array, lossless=True, effort=effort, bitspersample=bits,
                                    numthreads=1)
            if not np.array_equal(ic.jpegxl_decode(data), array):
                raise AssertionError("layout did not round-trip")
            total += len(data)
        return total, round(time.process_time() - start, 2)

    modulus = 1 << bits
    diff = [((r.astype(np.int32) - l) % modulus).astype(np.uint16) for l, r in zip(lefts, rights)]
    layouts = {
        "each image alone": lefts + rights,
        "pair stacked (left above right)": [np.vstack([l, r]) for l, r in zip(lefts, rights)],
        "pair as two channels": [np.dstack([l, r]) for l, r in zip(lefts, rights)],
        "left, right - left (mod 2^bits)": lefts + diff,
        "whole panorama stacked": [np.vstack(lefts + rights)],
    }
    rows = []
    for name, arrays in layouts.items():
        nbytes, seconds = size(arrays)
        rows.append({"layout": name, "bytes": nbytes, "encode_cpu_s": seconds})
    return rows
