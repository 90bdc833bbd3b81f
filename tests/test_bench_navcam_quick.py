"""The NavCam compression benchmark's quick mode measures every codec losslessly and saves."""
import json

from Ground.bench_navcam import main


def test_quick_navcam_benchmark_reports_and_saves(tmp_path, capsys):
    assert main(["--quick", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "navcam-quick.json").read_text())
    (row,) = doc["cases"]
    assert row["raw_bytes"] == 6 * 160 * 120 * 12 // 8
    assert 0 < row["jxl_bytes"] < row["png_bytes"]
    assert "JPEG-XL" in capsys.readouterr().out
    line = doc["summary"]["crossing"]
    assert line["jxl"]["byte_identical"] and line["raw"]["byte_identical"]
    assert line["raw"]["bytes"] == row["raw_bytes"] and line["jxl"]["bytes"] == row["jxl_bytes"]
    assert line["jxl"]["bytes"] < line["raw"]["bytes"]
    # The line time is the line's: no faster than its rate (small files pay per-file overhead).
    for codec in ("jxl", "raw"):
        assert 0.5 * 10_000 < line[codec]["payload_bytes_per_s"] < 10_000
    # The deployments' full-size UART frames cost less of the line than the driver's default.
    default = line["jxl_default_uart_frames"]
    assert line["jxl"]["uart_frame_payload"] > default["uart_frame_payload"]
    assert line["jxl"]["overhead"] < default["overhead"] and line["jxl"]["line_s"] < default["line_s"]
    # Every coder decodes to the camera's pixels, and none beats the noise's floor.
    table = doc["summary"]["coders"]
    coders = {r["codec"]: r for r in table["coders"]}
    assert all(r.get("lossless") for r in coders.values()), coders
    assert {"jpegxl_e6_12bit", "jpegls", "jpeg2k", "png9_all", "lerc"} <= set(coders)
    floor = table["noise_floor_bits_per_pixel"]
    assert 0 < floor < min(r["bits_per_pixel"] for r in coders.values())
    # Declaring 12 bits drops the 16-bit container: smaller at the same effort.
    assert coders["jpegxl_e3_12bit"]["bytes"] < coders["jpegxl_e3_16bit"]["bytes"]
    assert {r["layout"] for r in table["stereo_layouts"]} >= {"each image alone",
                                                               "left, right - left (mod 2^bits)"}
