"""Lossless JPEG-XL images: the size is read from the header before decoding, pixels round-trip
exactly, and a panorama stored as JPEG-XL loads to the same pixels as one stored as PNG."""
from __future__ import annotations

import numpy as np
import pytest

from Localizer.stereo import jxl
from Localizer.stereo.io import InputError, read_image, write_image_atomic


@pytest.mark.parametrize("height,width", [(480, 640), (960, 1280), (7, 13), (256, 256),
                                          (8, 16), (1, 1), (100, 2000), (2000, 100)])
def test_header_size_and_exact_round_trip(height, width):
    image = np.random.default_rng(height * width).integers(0, 4096, (height, width)).astype(np.uint16)
    data = jxl.encode(image, effort=1)
    assert jxl.image_size(data) == (width, height)
    assert np.array_equal(jxl.decode(data), image)


def test_not_jpeg_xl_is_refused_by_the_header_reader():
    for data in (b"", b"\x89PNG\r\n\x1a\n....", b"\x00\x00\x00\x0cJXL \x0d\x0a\x87\x0a"):
        with pytest.raises(jxl.JxlHeaderError):
            jxl.image_size(data)


def test_read_image_checks_the_size_before_decoding(tmp_path, monkeypatch):
    image = np.full((48, 64), 1000, np.uint16)
    path = tmp_path / "a.jxl"
    write_image_atomic(path, image)
    assert np.array_equal(read_image(path, shape=(48, 64)), image)
    decoded = []
    monkeypatch.setattr(jxl, "decode", lambda data: decoded.append(1))
    with pytest.raises(InputError, match="wrong size.*64x48.*expects 32x24"):
        read_image(path, shape=(24, 32))
    assert not decoded


def test_truncated_or_garbage_jpeg_xl_is_an_input_error(tmp_path):
    path = tmp_path / "a.jxl"
    write_image_atomic(path, np.arange(64 * 48, dtype=np.uint16).reshape(48, 64))
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match="corrupt"):
        read_image(path, shape=(48, 64))
    path.write_bytes(b"garbage" * 10)
    with pytest.raises(InputError, match="corrupt"):
        read_image(path)


def test_panorama_as_jpeg_xl_loads_the_same_pixels_as_png(tmp_path):
    from Localizer.render import Scene, Sun, render_panorama
    from Localizer.render.worlds import terrain_from_world
    from Localizer.stereo import Panorama, navcam_rig
    from Localizer.synthetic import make_world
    world = make_world("rocky", 3, size_m=32.0, res_m=0.25)
    pano, _ = render_panorama(Scene(terrain_from_world(world), Sun(250, 40)), navcam_rig(64, 48),
                              16.0, -16.0, 10.0, [(0.0, -25.0), (180.0, -25.0)], seed=1)
    a = Panorama.load(pano.save(tmp_path / "png"))
    b = Panorama.load(pano.save(tmp_path / "jxl", image_ext=".jxl"))
    assert (tmp_path / "jxl" / "w0_left.jxl").is_file()
    for wa, wb in zip(a.wedges, b.wedges):
        assert np.array_equal(wa.left, wb.left) and np.array_equal(wa.right, wb.right)


def test_pixels_that_differ_from_the_cameras_are_refused(tmp_path):
    """meta.pixels_md5 (the NavCam's MD5 of each image's pixels) is checked after decoding."""
    import hashlib
    import json
    from Localizer.render import Scene, Sun, render_panorama
    from Localizer.render.worlds import terrain_from_world
    from Localizer.stereo import Panorama, navcam_rig
    from Localizer.synthetic import make_world
    world = make_world("rocky", 4, size_m=32.0, res_m=0.25)
    pano, _ = render_panorama(Scene(terrain_from_world(world), Sun(250, 40)), navcam_rig(64, 48),
                              16.0, -16.0, 10.0, [(0.0, -25.0)], seed=2)
    md5 = {f"w0_{s}.jxl": hashlib.md5(np.ascontiguousarray(img, dtype="<u2").tobytes()).hexdigest()
           for s, img in (("left", pano.wedges[0].left), ("right", pano.wedges[0].right))}
    pano.meta = {"pixels_md5": md5}
    path = pano.save(tmp_path, image_ext=".jxl")
    Panorama.load(path)
    doc = json.loads(path.read_text())
    doc["meta"]["pixels_md5"]["w0_right.jxl"] = "0" * 32
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match="does not decode to the pixels taken"):
        Panorama.load(path)


def test_twelve_bits_declared_write_a_bare_codestream_that_round_trips():
    """The NavCam's images declare 12 bits: no 16-bit container (its boxes cost bytes on the
    line), the same pixels back, and a pixel that does not fit 12 bits is refused."""
    image = np.random.default_rng(12).integers(0, 4096, (96, 128)).astype(np.uint16)
    bare, boxed = jxl.encode(image, bits=12), jxl.encode(image)
    assert bare.startswith(jxl.SIGNATURE) and boxed.startswith(jxl.CONTAINER)
    assert len(bare) < len(boxed)
    assert jxl.image_size(bare) == (128, 96)
    decoded = jxl.decode(bare)
    assert decoded.dtype == np.uint16 and np.array_equal(decoded, image)
    image[5, 7] = 4096
    with pytest.raises(ValueError, match="4096 does not fit 12 bits"):
        jxl.encode(image, bits=12)
    with pytest.raises(ValueError, match="bits per sample must be 1-8"):
        jxl.encode(np.zeros((8, 8), np.uint8), bits=12)


def test_panorama_images_are_stored_with_the_cameras_bits(tmp_path):
    from Localizer.render import Scene, Sun, render_panorama
    from Localizer.render.worlds import terrain_from_world
    from Localizer.stereo import Panorama, navcam_rig
    from Localizer.synthetic import make_world
    world = make_world("rocky", 5, size_m=32.0, res_m=0.25)
    pano, _ = render_panorama(Scene(terrain_from_world(world), Sun(250, 40)), navcam_rig(64, 48),
                              16.0, -16.0, 10.0, [(0.0, -25.0)], seed=3)
    Panorama.load(pano.save(tmp_path, image_ext=".jxl"))
    data = (tmp_path / "w0_left.jxl").read_bytes()
    assert data.startswith(jxl.SIGNATURE)
    assert np.array_equal(jxl.decode(data), pano.wedges[0].left)
