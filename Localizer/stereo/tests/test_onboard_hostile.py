"""The onboard program treats its input as untrusted (issue 12, item 11).

Files are confined to the input file's folder, image sizes are checked from the header before decoding,
every malformed value exits 2 naming the field (the nine reported cases and the variants a careful tester
tries next, and random ones from hypothesis), ``--output`` errors are clear, and nothing but the result
file is created.
"""
import contextlib
import io
import json
import os
import shutil
import struct
import subprocess
import sys
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from Localizer import onboard
from Localizer.mappackage import save_map_package
from Localizer.render import Scene, Sun, render_panorama
from Localizer.render.worlds import local_position, terrain_from_world
from Localizer.stereo import navcam_rig
from Localizer.synthetic import make_case

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """A small valid input: map package, a 2-wedge 160x120 panorama in pano/, input.json."""
    d = tmp_path_factory.mktemp("hostile")
    case = make_case("rocky", 3)
    save_map_package(d / "site.cmap", case.orbital)
    le, ln = local_position(case.world, *case.truth, case.orbital.latitude_true_scale_deg)
    pano, _ = render_panorama(Scene(terrain_from_world(case.world), Sun(*case.rover_sun)), navcam_rig(160, 120),
                              le, ln, heading_deg=10.0, wedges=[(0.0, -25.0), (180.0, -25.0)], seed=3)
    pano.save(d / "pano")
    onboard.write_input(d / "input.json", map_file=d / "site.cmap", panorama_file=d / "pano" / "panorama.json",
                        prior=case.prior, search_radius_m=30.0, latitude_deg=case.world.latitude_deg,
                        sun=case.rover_sun)
    return d


def _copy(inputs: Path, tmp_path: Path) -> Path:
    dst = tmp_path / "in"
    shutil.copytree(inputs, dst, symlinks=True)
    return dst


def _main(args: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = onboard.main(args)
    return rc, err.getvalue()


def _localize(d: Path, out: Path | None = None) -> tuple[int, str, Path]:
    out = out or d / "result.json"
    rc, err = _main([str(d / "input.json"), "--output", str(out)])
    return rc, err, out


def _edit(path: Path, fn) -> None:
    doc = json.loads(path.read_text())
    fn(doc)
    path.write_text(json.dumps(doc))


def _refused(d: Path, *needles: str) -> str:
    rc, err, out = _localize(d)
    assert rc == 2, err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err and "internal failure" not in err
    for n in needles:
        assert n in err, err
    assert not out.exists()
    return err


def _set(path: list, value):
    """fn(doc) setting a nested key (path of keys/indices)."""
    def fn(doc):
        node = doc
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = value
    return fn


# --- confinement: absolute paths, '..', symbolic links out, special files -------------------------------------

def test_absolute_map_path_is_refused(inputs, tmp_path):
    d = _copy(inputs, tmp_path)
    _edit(d / "input.json", _set(["map", "file"], str(d / "site.cmap")))
    _refused(d, "input map.file", "absolute")


def test_dotdot_is_refused_even_back_inside(inputs, tmp_path):
    d = _copy(inputs, tmp_path)
    _edit(d / "input.json", _set(["map", "file"], "pano/../site.cmap"))
    _refused(d, "input map.file", "'..'")
    _edit(d / "input.json", _set(["map", "file"], "../in/site.cmap"))
    _refused(d, "input map.file", "'..'")


def test_symlink_out_is_refused_without_revealing_the_target(inputs, tmp_path):
    d = _copy(inputs, tmp_path)
    secret = tmp_path / "secret.bin"
    secret.write_bytes(b"top secret" * 100)
    (d / "link.cmap").symlink_to(secret)
    _edit(d / "input.json", _set(["map"], {"file": "link.cmap", "md5": "0" * 32}))
    err = _refused(d, "input map.file", "outside the input folder")
    import hashlib
    assert hashlib.md5(secret.read_bytes()).hexdigest() not in err and "secret" not in err
    # the same through a linked folder, and for an image named by the panorama
    (d / "outdir").symlink_to(tmp_path, target_is_directory=True)
    _edit(d / "input.json", _set(["map"], {"file": "outdir/secret.bin"}))
    _refused(d, "outside the input folder")


def test_symlink_inside_the_folder_is_fine(inputs, tmp_path):
    d = _copy(inputs, tmp_path)
    (d / "alias.cmap").symlink_to("site.cmap")
    _edit(d / "input.json", _set(["map", "file"], "alias.cmap"))
    rc, err, out = _localize(d)
    assert rc == 0, err


def test_image_links_and_absolute_names_in_the_panorama(inputs, tmp_path):
    d = _copy(inputs, tmp_path)
    _edit(d / "input.json", lambda doc: doc["panorama"].pop("md5"))
    _edit(d / "pano" / "panorama.json", _set(["wedges", 1, "right", "file"], "/etc/hostname"))
    _refused(d, "panorama wedges[1].right.file", "absolute")
    _edit(d / "pano" / "panorama.json", _set(["wedges", 1, "right", "file"], "../site.cmap"))
    _refused(d, "panorama wedges[1].right.file", "'..'")
    (d / "pano" / "zero.png").symlink_to("/dev/zero")
    _edit(d / "pano" / "panorama.json", _set(["wedges", 1, "right", "file"], "zero.png"))
    _refused(d, "panorama wedges[1].right.file", "outside the input folder")
    _edit(d / "pano" / "panorama.json", _set(["camera_model", "file"], "../../camera.json"))
    _refused(d, "panorama camera_model.file", "'..'")


def test_fifo_directory_and_loop_are_refused_without_blocking(inputs, tmp_path):
    d = _copy(inputs, tmp_path)
    os.mkfifo(d / "fifo.cmap")
    _edit(d / "input.json", _set(["map"], {"file": "fifo.cmap"}))
    _refused(d, "input map.file", "not a regular file")
    _edit(d / "input.json", _set(["map"], {"file": "pano"}))
    _refused(d, "input map.file", "not a regular file")
    (d / "loop").symlink_to("loop")
    _edit(d / "input.json", _set(["map"], {"file": "loop"}))
    _refused(d, "input map.file")


@pytest.mark.parametrize("name", ["", "a\x00b", "~/site.cmap", "x" * 5000])
def test_unusable_names(inputs, tmp_path, name):
    d = _copy(inputs, tmp_path)
    _edit(d / "input.json", _set(["map", "file"], name))
    _refused(d, "input map.file")


# --- sizes before decoding ---------------------------------------------------------------------------------

def _png_declaring(width: int, height: int, payload: int = 900_000) -> bytes:
    """A PNG whose header declares width x height 16-bit grey pixels, followed by ~payload bytes of data."""
    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    ihdr = struct.pack(">IIBBBBB", width, height, 16, 0, 0, 0, 0)
    data = zlib.compress(b"\x00" * (payload * 100), 9)[:payload]
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", data) + chunk(b"IEND", b"")


def test_huge_declared_png_is_refused_from_its_header(inputs, tmp_path, monkeypatch):
    d = _copy(inputs, tmp_path)
    _edit(d / "input.json", lambda doc: doc["panorama"].pop("md5"))
    _edit(d / "pano" / "panorama.json", lambda doc: doc["wedges"][0]["left"].pop("md5"))
    bomb = _png_declaring(30000, 30000)
    assert len(bomb) < 1_000_000
    (d / "pano" / "w0_left.png").write_bytes(bomb)
    import cv2

    def no_decode(*a, **k):
        raise AssertionError("the image was decoded before its size was checked")
    monkeypatch.setattr(cv2, "imdecode", no_decode)
    _refused(d, "wedge 0 left image", "wrong size", "30000x30000")


def test_huge_camera_model_is_refused(inputs, tmp_path):
    d = _copy(inputs, tmp_path)
    _edit(d / "input.json", lambda doc: doc["panorama"].pop("md5"))
    _edit(d / "pano" / "panorama.json", lambda doc: doc["camera_model"].pop("md5"))
    _edit(d / "pano" / "camera.json", lambda doc: doc["left"].update(width=30000, height=30000))
    _refused(d, "camera model", "left.width")


def test_colour_image_is_refused(inputs, tmp_path):
    import cv2
    d = _copy(inputs, tmp_path)
    _edit(d / "input.json", lambda doc: doc["panorama"].pop("md5"))
    _edit(d / "pano" / "panorama.json", lambda doc: doc["wedges"][1]["left"].pop("md5"))
    cv2.imwrite(str(d / "pano" / "w1_left.png"), np.zeros((120, 160, 3), np.uint8))
    _refused(d, "wedge 1 left image", "single-channel")


def test_oversized_input_file_is_refused_before_reading(inputs, tmp_path):
    d = _copy(inputs, tmp_path)
    doc = json.loads((d / "input.json").read_text())
    doc["padding"] = "x" * (2 << 20)
    (d / "input.json").write_text(json.dumps(doc))
    _refused(d, "input file", "bytes")


def _map_with(d: Path, fn) -> None:
    """Rewrite the map package's metadata (and members) with fn(meta, members)."""
    with zipfile.ZipFile(d / "site.cmap") as z:
        members = {n: z.read(n) for n in z.namelist()}
    meta = json.loads(members.pop("metadata.json"))
    fn(meta, members)
    with zipfile.ZipFile(d / "site.cmap", "w") as z:
        z.writestr("metadata.json", json.dumps(meta))
        for n, b in members.items():
            z.writestr(n, b, compress_type=zipfile.ZIP_DEFLATED)
    _edit(d / "input.json", lambda doc: doc["map"].pop("md5"))


def test_map_package_sizes_are_checked_before_decoding(inputs, tmp_path):
    d = _copy(inputs, tmp_path)
    _map_with(d, lambda meta, m: meta["images"]["appearance"].update(shape=[100000, 100000]))
    _refused(d, "appearance", "allowed")
    d = _copy(inputs, tmp_path / "b")
    _map_with(d, lambda meta, m: meta["images"]["dem"].update(shape=[20, 20]))
    _refused(d, "DEM", "header declares")
    d = _copy(inputs, tmp_path / "c")

    def bomb(meta, members):
        # deflates to a few kB; about 80 times the ~100 kB a 128 x 128 DEM member may have, refused from
        # the size the ZIP directory declares
        members["dem.jxl"] = b"\x00" * (8 << 20)
    _map_with(d, bomb)
    _refused(d, "dem.jxl", "allowed")


# --- the nine reported malformed values, and their neighbours --------------------------------------------------

NINE = [
    (["map", "file"], 5, "input map.file"),
    (["map", "file"], None, "input map.file"),
    (["map", "file"], ["site.cmap"], "input map.file"),
    (["options", "threads"], "2", "input options.threads"),
    (["options", "threads"], 1e30, "input options.threads"),
    (["options", "threads"], float("nan"), "input options.threads"),
    (["prior", "easting"], 10 ** 400, "input prior.easting"),
    (["search_radius_m"], 1e308, "input search_radius_m"),
]

NEIGHBOURS = [
    (["prior", "easting"], float("inf"), "input prior.easting"),
    (["prior", "northing"], True, "input prior.northing"),
    (["prior"], [1, 2, 3], "input 'prior'"),
    (["prior"], "here", "input 'prior'"),
    (["search_radius_m"], 0, "input search_radius_m"),
    (["search_radius_m"], -30, "input search_radius_m"),
    (["search_radius_m"], "30", "input search_radius_m"),
    (["search_radius_m"], 0.1, "search_radius_m"),
    (["latitude_deg"], 90, "input latitude_deg"),
    (["sun"], {"azimuth_deg": 200}, "input sun.elevation_deg"),
    (["sun"], {"azimuth_deg": 200, "elevation_deg": -5}, "input sun.elevation_deg"),
    (["sun"], [200, 40], "input sun"),
    (["options", "threads"], 0, "input options.threads"),
    (["options", "threads"], True, "input options.threads"),
    (["options", "threads"], 2.5, "input options.threads"),
    (["options", "method"], "magic", "input options.method"),
    (["options", "method"], 3, "input options.method"),
    (["options", "bogus"], 1, "input options"),
    (["options", "match"], {"dem_weight": "abc"}, "input options.match.dem_weight"),
    (["options", "match"], {"workers": 10 ** 9}, "input options.match.workers"),
    (["options", "match"], {"relight": "yes"}, "relight"),
    (["options", "match"], [1], "input options.match"),
    (["options", "pipeline"], {"res_m": 1e-9}, "input options.pipeline.res_m"),
    (["options", "pipeline"], {"grid_radius_m": 1e6}, "input options.pipeline.grid_radius_m"),
    (["options", "pipeline"], {"exclude_rover": "no"}, "input options.pipeline.exclude_rover"),
    (["options", "pipeline"], {"sgbm": {"block_size": 4}}, "input options.pipeline.sgbm"),
    (["options", "pipeline"], {"sgbm": {"mode": "fast"}}, "input options.pipeline.sgbm.mode"),
    (["options", "pipeline"], {"sgbm": []}, "input options.pipeline.sgbm"),
    (["map", "md5"], "xyz", "input map.md5"),
    (["map", "md5"], 12, "input map.md5"),
    (["map", "extra"], 1, "input map"),
    (["panorama"], None, "input has no 'panorama'"),
    (["panorama"], [], "input has no 'panorama'"),
    (["panorama", "file"], {"a": 1}, "input panorama.file"),
    (["format"], None, "input file format"),
]


@pytest.mark.parametrize("path,value,field", NINE + NEIGHBOURS)
def test_malformed_value_exits_2_naming_the_field(inputs, tmp_path, path, value, field):
    d = _copy(inputs, tmp_path)
    _edit(d / "input.json", lambda doc: doc.setdefault("options", {}))
    _edit(d / "input.json", _set(path, value))
    _refused(d, field)


def test_deeply_nested_json(inputs, tmp_path):
    d = _copy(inputs, tmp_path)
    text = (d / "input.json").read_text()
    (d / "input.json").write_text(text[:-2] + ', "junk": ' + "[" * 100000 + "]" * 100000 + "}\n")
    _refused(d, "input file", "nested deeper")


@pytest.mark.parametrize("content,needle", [
    (b"[1, 2]", "must hold a JSON object"),
    (b'"input"', "must hold a JSON object"),
    (b'{"format": "localizer-input/1", "format": "x"}', "duplicate key"),
    ('{"format": "é"}'.encode("utf-16"), "not UTF-8"),
    (b"\xff\xfe\x00", "not UTF-8"),
    (b'{"a": 1' + b"9" * 5000 + b"}", "input file"),
    (b"", "not valid JSON"),
])
def test_malformed_documents(inputs, tmp_path, content, needle):
    d = _copy(inputs, tmp_path)
    (d / "input.json").write_bytes(content)
    _refused(d, needle)


@pytest.mark.parametrize("edit,field", [
    (_set(["wedges"], []), "wedges"),
    (_set(["wedges", 0, "pan_deg"], "north"), "panorama wedges[0].pan_deg"),
    (_set(["wedges", 0, "tilt_deg"], 1e400), "panorama wedges[0].tilt_deg"),
    (_set(["wedges", 1, "left", "exposure_s"], 0), "panorama wedges[1].left.exposure_s"),
    (_set(["wedges", 1, "left", "exposure_s"], float("nan")), "panorama wedges[1].left.exposure_s"),
    (_set(["wedges", 1, "left", "md5"], []), "panorama wedges[1].left.md5"),
    (_set(["attitude"], {"heading_deg": "n"}), "attitude.heading_deg"),
    (_set(["attitude"], {"pitch_deg": 89}), "attitude.pitch_deg"),
    (_set(["meta"], [1]), "panorama meta"),
    (_set(["camera_model"], {"file": 7}), "panorama camera_model.file"),
])
def test_malformed_panorama_values(inputs, tmp_path, edit, field):
    d = _copy(inputs, tmp_path)
    _edit(d / "input.json", lambda doc: doc["panorama"].pop("md5"))
    _edit(d / "pano" / "panorama.json", edit)
    _refused(d, field)


@pytest.mark.parametrize("edit,field", [
    (_set(["left", "fx"], -1), "left.fx"),
    (_set(["left", "width"], "160"), "left.width"),
    (_set(["right", "distortion"], [0, 0, 0, 0, float("nan")]), "right.distortion[4]"),
    (_set(["right_from_left", "translation_m"], [0, 0, 0]), "baseline"),
    (_set(["right_from_left", "rotation_vector"], [1, 2]), "right_from_left.rotation_vector"),
    (_set(["bits"], 64), "bits"),
])
def test_malformed_camera_model(inputs, tmp_path, edit, field):
    d = _copy(inputs, tmp_path)
    _edit(d / "input.json", lambda doc: doc["panorama"].pop("md5"))
    _edit(d / "pano" / "panorama.json", lambda doc: doc["camera_model"].pop("md5"))
    _edit(d / "pano" / "camera.json", edit)
    _refused(d, "camera model", field)


# --- the output file -----------------------------------------------------------------------------------------

def test_output_naming_a_directory_or_a_missing_folder(inputs, tmp_path):
    d = _copy(inputs, tmp_path)
    rc, err, _ = _localize(d, d / "pano")
    assert rc == 2 and err.startswith("error: --output") and "directory" in err
    rc, err, _ = _localize(d, tmp_path / "no" / "such" / "result.json")
    assert rc == 2 and "does not exist" in err and "Traceback" not in err
    assert not (tmp_path / "no").exists()


def test_output_must_not_overwrite_an_input(inputs, tmp_path):
    d = _copy(inputs, tmp_path)
    before = (d / "input.json").read_bytes()
    rc, err, _ = _localize(d, d / "input.json")
    assert rc == 2 and "one of the input files" in err
    assert (d / "input.json").read_bytes() == before
    rc, err, _ = _localize(d, d / "site.cmap")
    assert rc == 2 and "one of the input files" in err


def test_output_symlink_is_replaced_not_followed(inputs, tmp_path):
    d = _copy(inputs, tmp_path)
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    (d / "result.json").symlink_to(victim)
    rc, err, out = _localize(d)
    assert rc == 0, err
    assert victim.read_text() == "keep me"
    assert not out.is_symlink() and onboard.verify_result(json.loads(out.read_text()))


def test_creates_nothing_but_the_result(inputs, tmp_path):
    d = _copy(inputs, tmp_path)
    work, tmp, outdir = tmp_path / "cwd", tmp_path / "tmp", tmp_path / "out"
    for p in (work, tmp, outdir):
        p.mkdir()
    before = sorted(str(p.relative_to(d)) for p in d.rglob("*"))
    env = dict(os.environ, TMPDIR=str(tmp), PYTHONPATH=str(REPO), HOME=str(work))
    p = subprocess.run([sys.executable, "-m", "Localizer", "localize", str(d / "input.json"),
                        "--output", str(outdir / "result.json")], cwd=work, env=env,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert sorted(str(p.relative_to(d)) for p in d.rglob("*")) == before
    assert [p.name for p in outdir.iterdir()] == ["result.json"]
    assert list(tmp.iterdir()) == [] and list(work.iterdir()) == []


# --- hypothesis: random hostile values anywhere in the input JSON ------------------------------------------

HOSTILE = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-10 ** 30, max_value=10 ** 30),
    st.sampled_from([10 ** 400, -10 ** 400, 0, -1, 1, 2 ** 63]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(["", "..", "../site.cmap", "/etc/passwd", "/dev/zero", "pano", "site.cmap", "\x00",
                     "census", "auto", "a" * 3000, "~", "pano/panorama.json"]),
    st.text(max_size=20),
    st.lists(st.integers(), max_size=3),
    st.dictionaries(st.sampled_from(["file", "md5", "easting", "northing", "x"]), st.integers(), max_size=3),
)

# Where a value goes: existing keys (replaced) and new ones (added).
PATHS = [
    ["format"], ["map"], ["map", "file"], ["map", "md5"], ["panorama"], ["panorama", "file"],
    ["panorama", "md5"], ["prior"], ["prior", "easting"], ["prior", "northing"], ["search_radius_m"],
    ["latitude_deg"], ["sun"], ["sun", "azimuth_deg"], ["sun", "elevation_deg"], ["options"],
    ["options", "method"], ["options", "threads"], ["options", "match"], ["options", "pipeline"],
    ["options", "match", "dem_weight"], ["options", "match", "min_overlap"], ["options", "match", "relight"],
    ["options", "match", "mi_bins"], ["options", "pipeline", "res_m"], ["options", "pipeline", "sgbm"],
    ["options", "pipeline", "dem_min_points"], ["extra"],
]


def _apply(doc: dict, path: list, value) -> bool:
    node = doc
    for k in path[:-1]:
        if not isinstance(node, dict):
            return False
        node = node.setdefault(k, {})
    if not isinstance(node, dict):
        return False
    node[path[-1]] = value
    return True


@settings(max_examples=120, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(edits=st.lists(st.tuples(st.sampled_from(PATHS), HOSTILE), min_size=1, max_size=3))
def test_hypothesis_hostile_input_json(inputs, tmp_path_factory, edits):
    d = tmp_path_factory.mktemp("h") / "in"
    shutil.copytree(inputs, d)
    doc = json.loads((inputs / "input.json").read_text())
    for path, value in edits:
        _apply(doc, path, value)
    (d / "input.json").write_text(json.dumps(doc))
    rc, err, out = _localize(d)
    assert rc in (0, 2), err
    if rc == 2:
        assert err.startswith("error: ") and "Traceback" not in err and not out.exists()
    else:
        assert onboard.verify_result(json.loads(out.read_text()))
