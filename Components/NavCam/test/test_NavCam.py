"""NavCam: a panorama rendered at the rover's true pose, stored losslessly compressed in the
RCE's storage after the modelled time, announced to mobility; bad commands refused."""
from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from Components.NavCam import imaging
from Components.NavCam.NavCam import NavCam
from Deployment.Sim.world import Pose, Sun, World
from Fw.runtime import seconds
from Fw.tester import tester_class as generated_tester

E, N = 4_354_000.0, 1_093_000.0


@pytest.fixture(scope="module")
def terrain():
    from Deployment.Sim import terrain as sim_terrain
    return sim_terrain.synthetic("rocky", 5, size_m=32.0, origin=(E - 16.0, N + 16.0), res_m=0.25)


class NavCamTester(generated_tester(NavCam)):
    seq = 0

    def cmd(self, name: str, *args) -> None:
        self.seq += 1
        getattr(self, f"sendCmd_{name}")(self.seq, *args)
        self.dispatchAll()

    def response(self, name: str):
        got = [r.response for r in self.cmd_responses
               if r.opcode == self.opcode(name) and r.cmd_seq == self.seq]
        return got[-1] if got else None

    def set_param(self, name: str, value) -> None:
        self.cmd(f"{name}_PRM_SET", value)
        assert self.response(f"{name}_PRM_SET") == "OK"

    def take(self, wedges: int, name: str, limit_s: float = 400.0):
        self.cmd("NAV_TAKE_PANORAMA", wedges, name)
        waited = 0.0
        while self.response("NAV_TAKE_PANORAMA") is None and waited < limit_s:
            self.runtime.run_for(seconds(1))
            waited += 1
        return self.response("NAV_TAKE_PANORAMA")


def make(tmp_path, terrain, *, world=True, storage=True, width=160) -> NavCamTester:
    component = NavCam("navCam", 0x1700, 16)
    if storage:
        component.configure(storage_root=tmp_path)
    if world:
        component.bind_world(World(true_pose=Pose(E, N, yaw_deg=40.0), detail_terrains=[terrain],
                                   seed=3))
    t = NavCamTester(component)
    t.use_runtime_time = True
    component.preamble()
    component.start(t.runtime)
    t.set_param("WIDTH", width)
    t.set_param("HEIGHT", width * 3 // 4)
    return t


def test_panorama_is_stored_compressed_after_the_modelled_time_and_announced(tmp_path, terrain):
    from Localizer.stereo import Panorama
    t = make(tmp_path, terrain)
    t.cmd("NAV_TAKE_PANORAMA", 3, "sol1")
    # 6 images x IMAGE_TIME_S (12 s): not done before, done at 72 s.
    t.runtime.run_for(seconds(71))
    assert t.response("NAV_TAKE_PANORAMA") is None
    t.runtime.run_for(seconds(2))
    assert t.response("NAV_TAKE_PANORAMA") == "OK"
    assert t.from_port["panoramaOut"] == [(0, "navcam/sol1/panorama.json")]
    folder = tmp_path / "navcam" / "sol1"
    doc = json.loads((folder / "panorama.json").read_text())
    names = [w[side]["file"] for w in doc["wedges"] for side in ("left", "right")]
    assert names == [f"w{i}_{s}.jxl" for i in range(3) for s in ("left", "right")]
    assert doc["meta"]["codec"] == "JXL" and doc["meta"]["binning"] == 5120 // 160
    taken = [e for e in t.events if e.name == "PanoramaTaken"][0].args
    stored = sum((folder / n).stat().st_size for n in names)
    assert taken[:4] == ["navcam/sol1/panorama.json", 6, stored, 6 * 160 * 120 * 12 // 8]
    assert 0.2 < taken[4] < 1.0 and taken[5] == "JXL"
    assert t.tlm_named("PanoramasTaken")[-1].value == 1
    assert t.tlm_named("LastCompressionRatio")[-1].value == pytest.approx(taken[4])
    # What the localizer will read decodes to the pixels the camera took.
    pano = Panorama.load(folder / "panorama.json")
    for i, wedge in enumerate(pano.wedges):
        assert imaging.pixel_md5(wedge.left) == doc["meta"]["pixels_md5"][f"w{i}_left.jxl"]
        assert imaging.pixel_md5(wedge.right) == doc["meta"]["pixels_md5"][f"w{i}_right.jxl"]
    # The camera looked from the rover's true pose.
    assert component_truth(t)["easting"] == E and component_truth(t)["heading_deg"] == 40.0


def test_images_are_jpeg_xl_declaring_the_cameras_12_bits(tmp_path, terrain):
    """What crosses the line is the codestream the measured choice writes (Localizer/stereo/jxl:
    its effort, 12 bits declared): no 16-bit container, nothing else in the file."""
    from Localizer.stereo import jxl
    t = make(tmp_path, terrain)
    assert t.take(3, "bits") == "OK"
    pano = t.component.last
    folder = tmp_path / "navcam" / "bits"
    from Localizer.stereo import Panorama
    loaded = Panorama.load(folder / "panorama.json")
    assert loaded.rig.bits == 12
    for i, wedge in enumerate(loaded.wedges):
        for side, image in (("left", wedge.left), ("right", wedge.right)):
            data = (folder / f"w{i}_{side}.jxl").read_bytes()
            assert data.startswith(jxl.SIGNATURE)
            assert data == jxl.encode(image, effort=jxl.EFFORT, bits=12)
    assert pano.stored_bytes == sum(p.stat().st_size for p in folder.glob("w*.jxl"))


def component_truth(t):
    return t.component.last.truth


def test_every_codec_stores_the_same_pixels(tmp_path, terrain):
    pixels = {}
    for codec in ("JXL", "PNG", "PGM"):
        t = make(tmp_path / codec, terrain, width=64)
        t.set_param("CODEC", codec)
        assert t.take(3, "p") == "OK"
        doc = json.loads((tmp_path / codec / "navcam/p/panorama.json").read_text())
        pixels[codec] = list(doc["meta"]["pixels_md5"].values())
        sizes = t.component.last.stored_bytes
        pixels[codec + "_bytes"] = sizes
    assert pixels["JXL"] == pixels["PNG"] == pixels["PGM"]
    assert pixels["JXL_bytes"] < pixels["PNG_bytes"] < pixels["PGM_bytes"]


@pytest.mark.parametrize("wedges,name,reason", [
    (2, "p", "wedges must be 3 to 5, got 2"),
    (6, "p", "wedges must be 3 to 5, got 6"),
    (3, "../escape", "bad panorama name"),
    (3, "a/b", "bad panorama name"),
    (3, ".hidden", "bad panorama name"),
    (3, "", "bad panorama name"),
])
def test_bad_arguments_are_refused(tmp_path, terrain, wedges, name, reason):
    t = make(tmp_path, terrain)
    t.cmd("NAV_TAKE_PANORAMA", wedges, name)
    assert t.response("NAV_TAKE_PANORAMA") == "VALIDATION_ERROR"
    refused = [e.args[0] for e in t.events if e.name == "CommandRefused"]
    assert refused and refused[0].startswith(reason)
    assert not (tmp_path / "navcam").exists() or not list((tmp_path / "navcam").iterdir())


def test_nothing_to_image_is_refused_with_the_reason(tmp_path, terrain):
    cases = []
    t = make(tmp_path / "a", terrain, world=False)
    t.cmd("NAV_TAKE_PANORAMA", 3, "p")
    cases.append((t, "no world to image"))
    t = make(tmp_path / "b", terrain)
    t.component.world.true_pose = Pose(E + 500.0, N)
    t.cmd("NAV_TAKE_PANORAMA", 3, "p")
    cases.append((t, "no terrain to image at map (4354500.0, 1093000.0)"))
    t = make(tmp_path / "c", terrain)
    t.component.world.clock = None
    t.component.world.sun = Sun(90.0, -10.0)
    t.cmd("NAV_TAKE_PANORAMA", 3, "p")
    cases.append((t, "the sun is below the horizon"))
    t = make(tmp_path / "d", terrain, storage=False)
    t.cmd("NAV_TAKE_PANORAMA", 3, "p")
    cases.append((t, "no storage configured"))
    t = make(tmp_path / "e", terrain)
    t.set_param("WIDTH", 100)
    t.cmd("NAV_TAKE_PANORAMA", 3, "p")
    cases.append((t, "WIDTH x HEIGHT must be 4:3"))
    for t, reason in cases:
        assert t.response("NAV_TAKE_PANORAMA") == "EXECUTION_ERROR"
        assert [e.args[0] for e in t.events if e.name == "CommandRefused"][0].startswith(reason)
        assert not t.from_port.get("panoramaOut")


def test_a_second_panorama_while_one_is_taken_is_busy(tmp_path, terrain):
    t = make(tmp_path, terrain)
    t.cmd("NAV_TAKE_PANORAMA", 3, "first")
    first = t.seq
    t.cmd("NAV_TAKE_PANORAMA", 3, "second")
    assert t.response("NAV_TAKE_PANORAMA") == "BUSY"
    t.runtime.run_for(seconds(80))
    assert [r.response for r in t.cmd_responses if r.cmd_seq == first] == ["OK"]
    assert not (tmp_path / "navcam" / "second").exists()


def test_a_panorama_replaces_one_of_the_same_name_and_leftovers_go_at_start(tmp_path, terrain):
    t = make(tmp_path, terrain)
    assert t.take(3, "p") == "OK"
    first = (tmp_path / "navcam/p/w0_left.jxl").read_bytes()
    t.set_param("WIDTH", 64)
    t.set_param("HEIGHT", 48)
    assert t.take(3, "p") == "OK"
    assert (tmp_path / "navcam/p/w0_left.jxl").read_bytes() != first
    assert sorted(p.name for p in (tmp_path / "navcam").iterdir()) == ["p"]
    # A power cut while storing leaves a hidden working folder; the next start removes it.
    (tmp_path / "navcam/.q.tmp-abc").mkdir()
    make(tmp_path, terrain)
    assert sorted(p.name for p in (tmp_path / "navcam").iterdir()) == ["p"]


def test_a_failing_render_stores_nothing_and_fails_the_command(tmp_path, terrain, monkeypatch):
    def broken(request, folder):
        (folder / "w0_left.jxl").write_bytes(b"half")
        raise MemoryError("out of memory while rendering")
    monkeypatch.setattr(imaging, "take", broken)
    t = make(tmp_path, terrain)
    assert t.take(3, "p") == "EXECUTION_ERROR"
    failed = [e.args for e in t.events if e.name == "PanoramaFailed"]
    assert failed == [["p", "MemoryError: out of memory while rendering"]]
    assert list((tmp_path / "navcam").iterdir()) == []
    assert not t.from_port.get("panoramaOut")


def test_the_seed_of_the_noise_is_deterministic(tmp_path, terrain):
    a, b = make(tmp_path / "a", terrain, width=64), make(tmp_path / "b", terrain, width=64)
    assert a.take(3, "p") == "OK" and b.take(3, "p") == "OK"
    assert a.component.last.pixel_md5s == b.component.last.pixel_md5s
    shutil.rmtree(tmp_path / "a")
    assert a.take(3, "p") == "OK"        # the next panorama has fresh noise
    assert a.component.last.pixel_md5s != b.component.last.pixel_md5s
    assert np.all([len(v) == 32 for v in a.component.last.pixel_md5s.values()])
