"""System figures for the framework benchmark: the simulated-to-wall ratio while a long
file crosses the serial line, and the dry-run wall time of the longest sequence in
Sequences/."""
from __future__ import annotations

import random
import tempfile
import time
from pathlib import Path

from Fw.model import PROJECT_ROOT
from Fw.runtime import US_PER_S
from Ground.simulation import SimulatedSystem


def uart_transfer(size: int, rate: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        sim = SimulatedSystem(Path(tmp), link_rate=rate)
        data = random.Random(0).randbytes(size)
        src = Path(tmp) / "Rce" / "images"
        src.mkdir(parents=True)
        (src / "pano.bin").write_bytes(data)
        sim.run(1)
        start_us = sim.runtime.now_us
        wall = time.perf_counter()
        sim.command("Rce.hbsFileSend.SendFile", "images/pano.bin", "/in/pano.bin")
        received = lambda: sim.recorder.named("Hbs.fileUplink.FileReceived")
        if not sim.run_until(received, 3 * size / rate + 60, step_s=1):
            raise RuntimeError("the file never reached the HBS")
        wall = time.perf_counter() - wall
        arrived_us = received()[0].time.microseconds - sim.runtime.epoch_us
        simulated = (arrived_us - start_us) / US_PER_S
        identical = (Path(tmp) / "Hbs" / "in" / "pano.bin").read_bytes() == data
    return {"bytes": size, "rate_bytes_per_s": rate, "simulated_s": round(simulated, 3),
            "payload_only_s": round(size / rate, 3),
            "overhead_pct": round(100 * (simulated * rate / size - 1), 2),
            "wall_s": round(wall, 3), "simulated_per_wall": round(simulated / wall, 1),
            "byte_identical": identical}


def longest_sequence_dry_run() -> dict:
    from Ground.dryrun import dry_run, parse
    sequences = sorted((PROJECT_ROOT / "Sequences").glob("*.seq"))

    def planned_s(path: Path) -> float:
        return sum(l.seconds + l.useconds / US_PER_S for l in parse(path) if l.relative)
    longest = max(sequences, key=planned_s)
    wall = time.perf_counter()
    report = dry_run(longest)
    wall = time.perf_counter() - wall
    return {"sequence": longest.name, "commands": len(report["commands"]),
            "simulated_s": report["simulated_s"], "wall_s": round(wall, 2),
            "simulated_per_wall": round(report["simulated_s"] / wall, 1), "ok": report["ok"]}


def system_benchmarks(quick: bool) -> dict:
    size = (256 << 10) if quick else (4 << 20)
    out = {"uart_transfer": [uart_transfer(size, 10_000), uart_transfer(size, 40_000)]}
    if not quick:
        out["dry_run_longest"] = longest_sequence_dry_run()
    return out
