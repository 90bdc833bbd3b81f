"""Map packages round-trip bit-exactly and damaged ones are reported, not misread."""

import json
import zipfile

import numpy as np
import pytest

from Localizer import MapPackageError, OrbitalMap
from Localizer.mappackage import load_map_package, quantised, save_map_package


def _map(dtype, masked=True, seed=0):
    rng = np.random.default_rng(seed)
    if np.dtype(dtype).kind == "f":
        app = rng.normal(100, 20, (64, 80)).astype(dtype)
    else:
        info = np.iinfo(dtype)
        app = rng.integers(info.min, info.max, (64, 80), endpoint=True).astype(dtype)
    dem = -2500.0 + np.cumsum(rng.normal(0, 0.3, (16, 20)), axis=1)
    av = dv = None
    if masked:
        av = np.ones(app.shape, bool)
        av[:10, :30] = False
        dv = np.ones(dem.shape, bool)
        dv[:3, :7] = False
    return OrbitalMap(app, dem, origin=(4354000.25, 1093000.75), appearance_valid=av, dem_valid=dv,
                      sun=(250.0, 40.0))


def _same(a, b):
    assert a.appearance.dtype == b.appearance.dtype
    assert np.array_equal(a.appearance, b.appearance, equal_nan=True)
    assert np.array_equal(a.appearance_valid, b.appearance_valid)
    assert np.array_equal(a.dem_valid, b.dem_valid)
    assert np.array_equal(a.dem, b.dem, equal_nan=True)
    assert a.origin == b.origin and a.sun == b.sun
    assert (a.appearance_res_m, a.dem_res_m, a.latitude_true_scale_deg) == \
        (b.appearance_res_m, b.dem_res_m, b.latitude_true_scale_deg)


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.int16, np.float32, np.float64])
@pytest.mark.parametrize("codec", ["jxl", "png"])
def test_round_trip_is_bit_exact(tmp_path, dtype, codec):
    m = _map(dtype)
    path = tmp_path / "map.lmap"
    save_map_package(path, m, codec=codec)
    back = load_map_package(path)
    _same(quantised(m), back)
    # the DEM is within half a centimetre of the original and re-saving is identical
    ok = m.dem_valid
    assert np.max(np.abs(back.dem[ok] - m.dem[ok])) <= 0.005 + 1e-9
    save_map_package(tmp_path / "again.lmap", back, codec=codec)
    _same(back, load_map_package(tmp_path / "again.lmap"))


def test_no_temp_files_left(tmp_path):
    save_map_package(tmp_path / "m.lmap", _map(np.uint8))
    assert [p.name for p in tmp_path.iterdir()] == ["m.lmap"]


def test_truncated_package(tmp_path):
    path = tmp_path / "m.lmap"
    save_map_package(path, _map(np.uint8))
    data = path.read_bytes()
    for cut in (10, len(data) // 2, len(data) - 5):
        path.write_bytes(data[:cut])
        with pytest.raises(MapPackageError, match="corrupt|truncated"):
            load_map_package(path)


def test_bit_flip_in_image_is_caught(tmp_path):
    path = tmp_path / "m.lmap"
    save_map_package(path, _map(np.uint8))
    with zipfile.ZipFile(path) as z:
        info = z.getinfo("appearance.jxl")
    data = bytearray(path.read_bytes())
    data[info.header_offset + 30 + len(info.filename) + 40] ^= 0x10
    path.write_bytes(bytes(data))
    with pytest.raises(MapPackageError, match="corrupt|checksum|CRC"):
        load_map_package(path)


def test_not_a_package_and_missing(tmp_path):
    with pytest.raises(MapPackageError, match="not found"):
        load_map_package(tmp_path / "nope.lmap")
    junk = tmp_path / "junk.lmap"
    junk.write_bytes(b"hello world" * 50)
    with pytest.raises(MapPackageError, match="corrupt|truncated"):
        load_map_package(junk)
    other = tmp_path / "other.zip"
    with zipfile.ZipFile(other, "w") as z:
        z.writestr("metadata.json", json.dumps({"format": "something-else"}))
    with pytest.raises(MapPackageError, match="not a"):
        load_map_package(other)


def test_wrong_version_and_missing_member(tmp_path):
    path = tmp_path / "m.lmap"
    save_map_package(path, _map(np.uint8))
    with zipfile.ZipFile(path) as z:
        meta = json.loads(z.read("metadata.json"))
        members = {n: z.read(n) for n in z.namelist() if n != "metadata.json"}
    for change, msg in [({"version": 99}, "version"), ({}, "missing")]:
        bad = dict(meta, **change)
        p2 = tmp_path / "bad.lmap"
        with zipfile.ZipFile(p2, "w") as z:
            z.writestr("metadata.json", json.dumps(bad))
            for n, b in members.items():
                if msg == "missing" and n.startswith("dem"):
                    continue
                z.writestr(n, b)
        with pytest.raises(MapPackageError, match=msg):
            load_map_package(p2)
