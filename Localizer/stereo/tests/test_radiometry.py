import numpy as np
import pytest

from Localizer.render import SensorModel, expose, flat_images
from Localizer.stereo.camera import navcam_intrinsics
from Localizer.stereo.radiometry import (RadiometricModel, _cli, fit_flat_field, identity_flat_field,
                                         normalise_exposures)
from Localizer.stereo.io import read_image, write_image_atomic

SENSOR = SensorModel()


def test_fit_recovers_vignetting_and_flattens(tmp_path):
    cam = navcam_intrinsics(160, 120)
    flats = flat_images(cam, SENSOR, count=4, seed=1)
    model = fit_flat_field(flats, dark_dn=SENSOR.dark_dn)
    # the renderer's falloff is cos(theta)^2 off axis: strong at the corners
    g = model.gain()
    assert g[0, 0] < 0.45 and g[60, 80] == pytest.approx(1.0, abs=0.01)
    fresh = flat_images(cam, SENSOR, count=1, seed=99)[0]
    corrected = model.correct(fresh, 1.0)
    smooth = corrected.reshape(12, 10, 16, 10).mean(axis=(1, 3))  # average out shot noise
    assert smooth.std() / smooth.mean() < 0.01
    raw_smooth = (fresh.astype(float) - SENSOR.dark_dn).reshape(12, 10, 16, 10).mean(axis=(1, 3))
    assert raw_smooth.std() / raw_smooth.mean() > 0.15


def test_model_is_a_few_hundred_bytes_and_roundtrips(tmp_path):
    cam = navcam_intrinsics(160, 120)
    flats = flat_images(cam, SENSOR, count=2, seed=2)
    m = RadiometricModel(fit_flat_field(flats, dark_dn=32), fit_flat_field(flats, dark_dn=32))
    m.save(tmp_path / "r.json")
    assert (tmp_path / "r.json").stat().st_size < 2048
    back = RadiometricModel.load(tmp_path / "r.json")
    np.testing.assert_allclose(back.left.gain(), m.left.gain())


def test_exposure_normalisation_makes_two_exposures_agree():
    cam = navcam_intrinsics(64, 48)
    rng = np.random.default_rng(0)
    scene = (0.1 + 0.2 * rng.random((48, 64))).astype(np.float32)
    sensor = SensorModel(read_noise_dn=0.0, electrons_per_dn=1e9, blur_sigma_px=0.0, vignetting_power=0.0)
    a, ta = expose(scene, cam, sensor, rng, exposure_s=0.004)
    b, tb = expose(scene, cam, sensor, rng, exposure_s=0.009)
    flat = identity_flat_field(64, 48)
    flat.dark_dn = sensor.dark_dn
    ca, cb = flat.correct(a, ta), flat.correct(b, tb)
    assert np.abs(a.astype(float) - b).mean() > 100  # raw DN differ a lot
    np.testing.assert_allclose(ca, cb, rtol=0.02, atol=float(ca.max()) * 0.01)
    u8, _ = normalise_exposures([ca, cb])
    assert np.abs(u8[0].astype(int) - u8[1]).max() <= 3


def test_cli_fits_from_files(tmp_path):
    cam = navcam_intrinsics(96, 72)
    files = []
    for i, f in enumerate(flat_images(cam, SENSOR, count=2, seed=5)):
        p = tmp_path / f"flat{i}.png"
        write_image_atomic(p, f)
        files.append(str(p))
    out = tmp_path / "radiometry.json"
    assert _cli(["fit", "--left", *files, "--right", *files, "--dark-dn", "32", "--out", str(out)]) == 0
    m = RadiometricModel.load(out)
    assert m.left.coefficients[0] < -0.3
    assert read_image(files[0]).dtype == np.uint16
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not a png")
    assert _cli(["fit", "--left", str(bad), "--right", *files, "--out", str(tmp_path / "x.json")]) == 2
