"""JPEG-XL lossless images (imagecodecs): encode, and read the image size from the header
before decoding, so an image of the wrong size is refused without decoding it.

The size is in the codestream's SizeHeader (ISO/IEC 18181-1, section "SizeHeader"): after the
signature FF 0A, read least-significant bit first. The codestream is either the whole file or,
in the ISOBMFF container imagecodecs writes, the payload of a `jxlc` box (or the first `jxlp`
box after its 4-byte index).
"""
from __future__ import annotations

import struct

SIGNATURE = b"\xff\x0a"
CONTAINER = b"\x00\x00\x00\x0cJXL \x0d\x0a\x87\x0a"
# The aspect ratios of SizeHeader.ratio 1..7: width = height * num / den.
RATIOS = {1: (1, 1), 2: (12, 10), 3: (4, 3), 4: (3, 2), 5: (16, 9), 6: (5, 4), 7: (2, 1)}
MAX_BOXES = 64


class JxlHeaderError(ValueError):
    """Not a JPEG-XL file, or its header cannot be read."""


def _codestream(data: bytes) -> bytes:
    if data.startswith(SIGNATURE):
        return data
    if not data.startswith(CONTAINER):
        raise JxlHeaderError("not a JPEG-XL file (no codestream signature or container)")
    offset = 0
    for _ in range(MAX_BOXES):
        if offset + 8 > len(data):
            break
        size, kind = struct.unpack(">I4s", data[offset:offset + 8])
        header = 8
        if size == 1:
            if offset + 16 > len(data):
                break
            size = struct.unpack(">Q", data[offset + 8:offset + 16])[0]
            header = 16
        elif size == 0:
            size = len(data) - offset
        if size < header:
            raise JxlHeaderError(f"a container box at byte {offset} has a bad size {size}")
        payload = data[offset + header:offset + size]
        if kind == b"jxlc":
            return payload
        if kind == b"jxlp":
            return payload[4:]
        offset += size
    raise JxlHeaderError("the JPEG-XL container has no codestream box")


class _Bits:
    def __init__(self, data: bytes):
        self.data, self.pos = data, 0

    def read(self, n: int) -> int:
        value = 0
        for i in range(n):
            byte = self.pos >> 3
            if byte >= len(self.data):
                raise JxlHeaderError("the JPEG-XL header is truncated")
            value |= ((self.data[byte] >> (self.pos & 7)) & 1) << i
            self.pos += 1
        return value

    def u32(self, bits: tuple[int, int, int, int]) -> int:
        return 1 + self.read(bits[self.read(2)])


_DIM_BITS = (9, 13, 18, 30)


def image_size(data: bytes) -> tuple[int, int]:
    """(width, height) of a JPEG-XL image from its header, without decoding."""
    stream = _codestream(data)
    if not stream.startswith(SIGNATURE):
        raise JxlHeaderError("the JPEG-XL codestream has no signature")
    bits = _Bits(stream[2:2 + 16])
    small = bits.read(1)                   # both sides multiples of 8, at most 256
    height = (bits.read(5) + 1) * 8 if small else bits.u32(_DIM_BITS)
    ratio = bits.read(3)
    if ratio:
        num, den = RATIOS[ratio]
        width = height * num // den
    else:
        width = (bits.read(5) + 1) * 8 if small else bits.u32(_DIM_BITS)
    return width, height


# The NavCam's effort, chosen by measurement (python -m Ground.bench_navcam, BENCHMARKS.md): on
# the flight panorama effort 6 is 1.9 % smaller than effort 3 and within 0.6 % of efforts 7-9,
# which take 1.3-3.9x its encode time.
EFFORT = 6


def encode(image, effort: int = EFFORT, bits: int | None = None) -> bytes:
    """Lossless JPEG-XL of a uint8/uint16 monochrome image.

    `bits` declares the significant bits per sample (the NavCam's 12): the codestream then says
    12-bit and is written bare, without the ISOBMFF container (and its level box) that a 16-bit
    declaration needs. The pixels must fit it: ValueError otherwise (JPEG-XL would not keep
    them)."""
    import imagecodecs
    import numpy as np
    if bits is not None:
        limit = 8 if image.dtype == np.uint8 else 16
        if not 1 <= bits <= limit:
            raise ValueError(f"bits per sample must be 1-{limit} for {image.dtype}, got {bits}")
        if image.size and int(image.max()) >> bits:
            raise ValueError(f"a pixel of {int(image.max())} does not fit {bits} bits")
    return bytes(imagecodecs.jpegxl_encode(image, lossless=True, effort=effort,
                                           bitspersample=bits))


def decode(data: bytes):
    import imagecodecs
    return imagecodecs.jpegxl_decode(data)
