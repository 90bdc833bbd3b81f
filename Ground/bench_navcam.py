"""The NavCam panorama's size and time on the 10 KB/s line: every lossless coder against raw
12-bit, the sensor noise's floor, across terrains, wedge counts and image sizes, and the crossing
itself through the simulated system.

    python -m Ground.bench_navcam [--quick] [--out bench-results/navcam]

The target (issue 10): the panorama that takes ~30 minutes of line time raw (the paper's
figure: five wedges at 1280x960, 12-bit) crosses in 15 minutes or less.

1. Coders (Ground/bench_navcam_codecs): on the reference flight panorama (rocky, five wedges,
   1280x960, 4x4 binning), every lossless coder imagecodecs offers for 12-bit greyscale: bytes,
   encode/decode CPU seconds, every image checked to decode to its pixels; the line minutes of
   each are its bytes times the line factor the crossing measures (framing, headers and
   acknowledgements included). The noise floor: what the sensor model's shot and read noise
   alone cost. Stereo layouts: the chosen coder over other arrangements of the pair.
2. Cases: terrains, wedge counts, sizes, binning: raw 12-bit (1.5 bytes a pixel), JPEG-XL as the
   NavCam stores it (Localizer/stereo/jxl: effort EFFORT, 12 bits declared), JPEG-XL effort 3 as
   a 16-bit image (the first choice), PNG level 9; payload minutes = bytes / rate.
3. Crossing: the reference panorama as the NavCam stores it and as raw 12-bit files, each image
   sent with HELO_SEND_FILE through the whole simulated system (RCE + HBS + the 10 KB/s line,
   HELO chunks and acknowledgements, hub and UART framing) in virtual time; once more with the
   UART's default 512-byte frames instead of the deployments' 4095 (Deployment/services.py
   LINE_FRAME_PAYLOAD), to show what the framing costs. Line time from the first send to the
   last completion, every file checked byte-identical on the HBS, against the 15-minute target.
Figures are printed and saved as JSON.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from Ground import bench_navcam_codecs as codecs
from Ground.bench_results import save

RATE_B_S = 10_000
TARGET_MIN = 15.0
REFERENCE = dict(kind="rocky", seed=1, wedges=5, width=1280, binning=True)
QUICK_REFERENCE = dict(kind="rocky", seed=1, wedges=3, width=160, binning=True)


def _request(kind: str, seed: int, wedges: int, width: int, binning: bool):
    from Components.NavCam import imaging
    from Deployment.Sim import terrain as sim_terrain
    terrain = sim_terrain.synthetic(kind, seed, size_m=64.0, origin=(0.0, 64.0), res_m=0.125)
    return imaging.Request(terrain=terrain, easting=32.0, northing=32.0, heading_deg=30.0,
                           sun=(255.0, 30.0), wedges=wedges, tilt_deg=-25.0, width=width,
                           height=width * 3 // 4, binning=(5120 // width) if binning else 1,
                           suffix=".jxl", codec="JXL", seed=seed)


def render(spec: dict):
    """(request, panorama, render seconds) of a case."""
    from Components.NavCam import imaging
    request = _request(**spec)
    start = time.perf_counter()
    panorama, _ = imaging.render(request)
    return request, panorama, time.perf_counter() - start


def _images(panorama) -> list[np.ndarray]:
    return [image for wedge in panorama.wedges for image in (wedge.left, wedge.right)]


def _stored(image: np.ndarray, bits: int) -> bytes:
    """An image as the NavCam stores it (Localizer/stereo/jxl.encode, its effort)."""
    from Localizer.stereo import jxl
    return jxl.encode(image, bits=bits)


def _raw12(image: np.ndarray) -> bytes:
    """12-bit packed: two pixels in three bytes (the camera's raw format)."""
    flat = image.astype("<u2").ravel()
    if flat.size % 2:
        flat = np.append(flat, 0)
    a, b = flat[0::2], flat[1::2]
    packed = np.stack([a & 0xFF, (a >> 8) | ((b & 0x0F) << 4), b >> 4], axis=1)
    return packed.astype(np.uint8).tobytes()


def crossing(files: dict[str, bytes], rate: int = RATE_B_S,
             frame_payload: int | None = None) -> dict:
    """Sends the files RCE -> HBS one HELO_SEND_FILE after the other (as onboard_gl.seq does)
    on the simulated system in virtual time; the line time from the first dispatch to the last
    SendComplete, every file checked byte-identical on the HBS, and the bytes the line carried
    towards the HBS. `frame_payload` overrides both UARTs' frame size."""
    import logging
    import tempfile
    from Fw.runtime import US_PER_S
    from Ground.simulation import SimulatedSystem
    logging.getLogger("fsw.events").setLevel(logging.CRITICAL + 1)
    send = "Rce.heloManager.HELO_SEND_FILE"
    complete = "Rce.heloManager.SendComplete"
    with tempfile.TemporaryDirectory(prefix="bench-navcam-") as tmp:
        sim = SimulatedSystem(Path(tmp), link_rate=rate)
        if frame_payload is not None:
            for deployment, uart in ((sim.system.rce, "hbsUart"), (sim.system.hbs, "rceUart")):
                if not deployment[uart].configure(max_frame_payload=frame_payload):
                    raise ValueError(f"frame payload {frame_payload} refused")
        folder = Path(tmp) / "Rce" / "navcam" / "bench"
        folder.mkdir(parents=True)
        for name, data in files.items():
            (folder / name).write_bytes(data)
        sim.run(1)
        wire = sim.system.link.wire_from(sim.system.rce["hbsUart"])
        wire_before = wire.stats.bytes_offered
        start_us = sim.runtime.now_us
        wall = time.perf_counter()
        for index, name in enumerate(files, 1):
            sim.command(send, f"navcam/bench/{name}", f"gl/in/{name}")
            done = lambda: len(sim.recorder.named(complete)) >= index or sim.errored(send)
            # Fine steps: the next send goes out as soon as the last completes, as in a sequence.
            if not sim.run_until(done, 4 * len(files[name]) / rate + 600, step_s=0.05):
                raise RuntimeError(f"HELO_SEND_FILE of {name} never completed")
            if sim.errored(send):
                raise RuntimeError(f"HELO_SEND_FILE of {name} failed")
        last = sim.recorder.named(complete)[-1]
        line_s = (last.time.microseconds - sim.runtime.epoch_us - start_us) / US_PER_S
        identical = all((Path(tmp) / "Hbs" / "gl" / "in" / name).read_bytes() == data
                        for name, data in files.items())
        line_bytes = wire.stats.bytes_offered - wire_before
        frame = sim.system.rce["hbsUart"].max_frame_payload
        wall = time.perf_counter() - wall
    size = sum(len(d) for d in files.values())
    return {"files": len(files), "bytes": size, "line_s": round(line_s, 1),
            "line_min": round(line_s / 60, 2), "payload_bytes_per_s": round(size / line_s),
            "line_bytes_to_hbs": line_bytes, "overhead": round(line_bytes / size - 1, 4),
            "line_factor": round(line_s * rate / size, 5), "uart_frame_payload": frame,
            "byte_identical": identical, "wall_s": round(wall, 1)}


def crossing_case(images: list[np.ndarray], bits: int, default_frames: bool = True) -> dict:
    """The panorama as the NavCam stores it and raw, each across the line; also as stored with
    the UART driver's default frames (the framing before this measurement)."""
    from Drv.SimUart.SimUart import DEFAULT_MAX_FRAME_PAYLOAD
    stored, raw = {}, {}
    for i, image in enumerate(images):
        wedge, side = divmod(i, 2)
        name = f"w{wedge}_{('left', 'right')[side]}"
        stored[f"{name}.jxl"] = _stored(image, bits)
        raw[f"{name}.raw12"] = _raw12(image)
    out = {"jxl": crossing(stored), "raw": crossing(raw), "target_min": TARGET_MIN}
    if default_frames:
        out["jxl_default_uart_frames"] = crossing(stored, frame_payload=DEFAULT_MAX_FRAME_PAYLOAD)
    out["within_target"] = out["jxl"]["line_min"] <= TARGET_MIN
    out["speed_up"] = round(out["raw"]["line_s"] / out["jxl"]["line_s"], 3)
    return out


def case(spec: dict, rendered=None) -> dict:
    """One panorama: raw, as stored (JPEG-XL, the NavCam's effort, 12 bits), JPEG-XL effort 3
    as 16-bit (the first choice) and PNG level 9, in payload minutes. `rendered`: the case's
    (request, panorama, render seconds) when already rendered."""
    from Localizer.stereo import jxl
    request, panorama, render_s = rendered or render(spec)
    images = _images(panorama)
    bits = panorama.rig.bits
    raw = len(images) * request.width * request.height * bits // 8
    row = {**spec, "height": request.height, "binning": request.binning, "images": len(images),
           "raw_bytes": raw, "raw_line_min": round(raw / RATE_B_S / 60, 2),
           "render_s": round(render_s, 2), "jxl_effort": jxl.EFFORT}
    measured = {
        "jxl": codecs.Coder("jxl", lambda a: _stored(a, bits), lambda d, shape: jxl.decode(d)),
        "jxl_e3_16bit": codecs._jxl(3, None),
        "png": codecs._png("ALL"),
    }
    for key, coder in measured.items():
        m = codecs.measure(coder, images)
        if not m["lossless"]:
            raise AssertionError(f"{key} is not lossless")
        row[f"{key}_bytes"] = m["bytes"]
        row[f"{key}_ratio"] = round(m["bytes"] / raw, 4)
        row[f"{key}_line_min"] = round(m["bytes"] / RATE_B_S / 60, 2)
        row[f"{key}_encode_s"] = m["encode_cpu_s"]
    return row


def cases(quick: bool) -> list[dict]:
    if quick:
        return [QUICK_REFERENCE]
    out = [dict(REFERENCE, kind=k) for k in ("rocky", "plains", "dunes")]
    out += [dict(REFERENCE, wedges=w) for w in (3, 4)]
    out += [dict(REFERENCE, binning=False)]
    out += [dict(REFERENCE, width=w) for w in (640, 320)]
    return out


def summarize(rows: list[dict]) -> dict:
    flight = [r for r in rows if r["width"] == 1280 and r["wedges"] == 5 and r["binning"] > 1]
    summary = {"target_min": TARGET_MIN, "rate_bytes_per_s": RATE_B_S}
    if flight:
        for codec in ("jxl", "jxl_e3_16bit", "png"):
            minutes = [r[f"{codec}_line_min"] for r in flight]
            summary[f"flight_{codec}_payload_min"] = {
                "min": min(minutes), "max": max(minutes), "mean": round(statistics.mean(minutes), 2)}
        summary["flight_raw_payload_min"] = flight[0]["raw_line_min"]
        summary["flight_cases"] = len(flight)
    return summary


def coder_table(images: list[np.ndarray], sensor, factor: float, quick: bool) -> dict:
    """Every coder on the reference images, with line minutes at the measured line factor."""
    rows = codecs.measure_all(images, quick)
    for row in rows:
        if "bytes" in row:
            row["line_min"] = round(row["bytes"] * factor / RATE_B_S / 60, 2)
    floor = codecs.noise_floor_bits(images, sensor)
    pixels = sum(image.size for image in images)
    return {"coders": rows, "not_applicable": codecs.NOT_APPLICABLE,
            "noise_floor_bits_per_pixel": round(floor, 3),
            "noise_floor_line_min": round(floor * pixels / 8 * factor / RATE_B_S / 60, 2)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m Ground.bench_navcam", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("bench-results") / "navcam")
    args = parser.parse_args(argv)
    from Localizer.render.navcam import SensorModel
    from Localizer.stereo import jxl

    # The reference panorama: its crossing first (the line factor), then every coder on it.
    reference = QUICK_REFERENCE if args.quick else REFERENCE
    rendered = render(reference)
    request, panorama, _ = rendered
    images = _images(panorama)
    bits = panorama.rig.bits
    line = crossing_case(images, bits)
    print(f"across the line ({reference['wedges']} wedges {request.width}x{request.height}, "
          f"HELO_SEND_FILE per image, virtual time): raw 12-bit {line['raw']['line_min']:.2f} "
          f"min, JPEG-XL effort {jxl.EFFORT} 12-bit {line['jxl']['line_min']:.2f} min "
          f"({line['speed_up']:.2f}x; target {TARGET_MIN:g} min: "
          f"{'met' if line['within_target'] else 'NOT met'}); line overhead "
          f"{100 * line['jxl']['overhead']:.2f} % with {line['jxl']['uart_frame_payload']}-byte "
          f"UART frames, {100 * line['jxl_default_uart_frames']['overhead']:.2f} % "
          f"({line['jxl_default_uart_frames']['line_min']:.2f} min) with "
          f"{line['jxl_default_uart_frames']['uart_frame_payload']}; byte-identical "
          f"{line['jxl']['byte_identical'] and line['raw']['byte_identical']}", flush=True)
    sensor = SensorModel(bits=bits, binning=request.binning)
    table = coder_table(images, sensor, line["jxl"]["line_factor"], args.quick)
    print(f"coders on the same {len(images)} images (line factor "
          f"{line['jxl']['line_factor']:.4f}; noise floor {table['noise_floor_bits_per_pixel']:.3f}"
          f" bits a pixel = {table['noise_floor_line_min']:.2f} min):", flush=True)
    for row in table["coders"]:
        if "error" in row:
            print(f"  {row['codec']:>18}: {row['error']}")
            continue
        print(f"  {row['codec']:>18}: {row['bytes']:>11,} B {row['bits_per_pixel']:6.3f} bpp "
              f"{row['line_min']:6.2f} min on the line, encode {row['encode_cpu_s']:6.2f} s "
              f"decode {row['decode_cpu_s']:5.2f} s CPU, lossless {row['lossless']}", flush=True)
    table["stereo_layouts"] = codecs.stereo_layouts(images[0::2], images[1::2], jxl.EFFORT, bits)
    for row in table["stereo_layouts"]:
        print(f"  layout {row['layout']:>32}: {row['bytes']:>11,} B "
              f"({row['encode_cpu_s']:.1f} s)", flush=True)

    rows = []
    for spec in cases(args.quick):
        row = case(spec, rendered if spec == reference else None)
        rows.append(row)
        print(f"{row['kind']:>6} seed {row['seed']} {row['wedges']} wedges {row['width']}x"
              f"{row['height']} binning {row['binning']}: raw {row['raw_line_min']:.1f} min, "
              f"JPEG-XL e{jxl.EFFORT} 12-bit {row['jxl_ratio']:.3f} = {row['jxl_line_min']:.2f} "
              f"min ({row['jxl_encode_s']:.1f} s), e3 16-bit {row['jxl_e3_16bit_ratio']:.3f}, "
              f"PNG {row['png_ratio']:.3f} = {row['png_line_min']:.1f} min (payload)", flush=True)
    summary = summarize(rows)
    summary["crossing"] = line
    summary["coders"] = table
    path = save({"summary": summary, "cases": rows}, args.out,
                "navcam-quick.json" if args.quick else "navcam.json")
    print(f"written to {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
