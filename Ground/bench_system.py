"""System figures: how the cost of a virtual-time run grows with the work and with the plan's
duration.

    python -m Ground.bench_system [--quick] [--cycles skip|tick] [--out bench-results]

- the same command plan stretched over 1 h, 6 h, 24 h and 72 h of plan time (dry runs):
  wall time, scheduler events processed, simulated-to-wall ratio;
- the idle whole system (RCE + HBS + serial line, nothing commanded);
- `Sequences/long_plan.seq` (the longest sequence in Sequences/), dry-run;
- a 4 MiB file RCE -> HBS over the 10 KB/s line (and at 40 KB/s), where the work is real.

`--cycles tick` measures the tick-by-tick mode (every rate-group cycle run) for comparison.
The targets of issue 11 are checked and printed; they are figures, not tests.
"""
from __future__ import annotations

import argparse
import json
import os
import random
import sys
import tempfile
import time
from pathlib import Path

from Fw.model import PROJECT_ROOT
from Fw.runtime import US_PER_S
from Ground import bench_results
from Ground.simulation import SimulatedSystem

PLAN_HOURS = (1, 6, 24, 72)
QUICK_PLAN_HOURS = (1, 6)

TARGETS = {
    "idle_per_wall": 20_000,           # idle whole system, simulated/wall
    "long_plan_wall_s": 3.0,           # Sequences/long_plan.seq dry run
    "plan_72h_over_6h": 2.0,           # wall(72 h plan) / wall(6 h plan)
    "uart_10k_per_wall": 267,          # 4 MiB at 10 KB/s, recorded before issue 11
}


def _events(runtime) -> int:
    return getattr(runtime, "events_processed", 0)


def _cpu_s() -> float:
    """CPU seconds of this process and its finished children (fprime-seqgen): on a shared
    machine a steadier measure than wall time, which the targets use."""
    children = os.times()
    return time.process_time() + children.children_user + children.children_system


class Stopwatch:
    def __enter__(self):
        self.wall, self.cpu = time.perf_counter(), _cpu_s()
        return self

    def __exit__(self, *exc):
        self.wall = time.perf_counter() - self.wall
        self.cpu = _cpu_s() - self.cpu


# ------------------------------------------------------------------- stretched plans
def stretched_plan_text(hours: float) -> str:
    """The same five commands, the gaps between them stretched to fill `hours` of plan."""
    gap = int(hours * 3600 / 4)
    stamp = f"R{gap // 3600:02d}:{gap % 3600 // 60:02d}:{gap % 60:02d}"
    return "\n".join([
        f"; the benchmark's plan stretched over {hours} h",
        'R00:00:00 Rce.cmdDisp.CMD_NO_OP_STRING "plan start"',
        f"{stamp} Hbs.cmdDisp.CMD_NO_OP",
        f"{stamp} Rce.prmDb.PRM_SAVE_FILE",
        f'{stamp} Rce.hbsFileSend.SendFile "PrmDb.dat" "/in/params.dat"',
        f'{stamp} Hbs.cmdDisp.CMD_NO_OP_STRING "plan end"',
        ""])


def _dry_run(path: Path, cycles: str | None) -> dict:
    from Ground.dryrun import dry_run
    kw = {"idle_cycles": cycles} if cycles else {}
    with Stopwatch() as took:
        report = dry_run(path, **kw)
    return {"commands": len(report["commands"]), "simulated_s": report["simulated_s"],
            "wall_s": round(took.wall, 3), "cpu_s": round(took.cpu, 3),
            "events": report.get("events_processed"),
            "simulated_per_wall": round(report["simulated_s"] / took.wall, 1), "ok": report["ok"]}


def stretched_plan(hours: float, cycles: str | None) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"plan_{hours}h.seq"
        path.write_text(stretched_plan_text(hours))
        return {"plan_hours": hours, **_dry_run(path, cycles)}


def longest_sequence_dry_run(cycles: str | None) -> dict:
    from Ground.dryrun import parse
    sequences = sorted((PROJECT_ROOT / "Sequences").glob("*.seq"))

    def planned_s(path: Path) -> float:
        return sum(l.seconds + l.useconds / US_PER_S for l in parse(path) if l.relative)
    longest = max(sequences, key=planned_s)
    return {"sequence": longest.name, **_dry_run(longest, cycles)}


# ---------------------------------------------------------------------- whole system
def _system(tmp: Path, cycles: str | None, **kw) -> SimulatedSystem:
    if cycles:
        kw["idle_cycles"] = cycles
    return SimulatedSystem(tmp, **kw)


def idle_system(virtual_s: float, cycles: str | None) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        sim = _system(Path(tmp), cycles)
        sim.run(10)   # start-up: registrations, first telemetry
        events = _events(sim.runtime)
        with Stopwatch() as took:
            sim.run(virtual_s)
        return {"virtual_s": virtual_s, "wall_s": round(took.wall, 6),
                "cpu_s": round(took.cpu, 6), "events": _events(sim.runtime) - events,
                "simulated_per_wall": round(virtual_s / took.wall, 1)}


def uart_transfer(size: int, rate: int, cycles: str | None) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        sim = _system(Path(tmp), cycles, link_rate=rate)
        data = random.Random(0).randbytes(size)
        src = Path(tmp) / "Rce" / "images"
        src.mkdir(parents=True)
        (src / "pano.bin").write_bytes(data)
        sim.run(1)
        start_us = sim.runtime.now_us
        events = _events(sim.runtime)
        received = lambda: sim.recorder.named("Hbs.fileUplink.FileReceived")
        with Stopwatch() as took:
            sim.command("Rce.hbsFileSend.SendFile", "images/pano.bin", "/in/pano.bin")
            if not sim.run_until(received, 3 * size / rate + 60, step_s=1):
                raise RuntimeError("the file never reached the HBS")
        wall = took.wall
        arrived_us = received()[0].time.microseconds - sim.runtime.epoch_us
        simulated = (arrived_us - start_us) / US_PER_S
        identical = (Path(tmp) / "Hbs" / "in" / "pano.bin").read_bytes() == data
        return {"bytes": size, "rate_bytes_per_s": rate, "simulated_s": round(simulated, 3),
                "payload_only_s": round(size / rate, 3),
                "overhead_pct": round(100 * (simulated * rate / size - 1), 2),
                "wall_s": round(wall, 3), "cpu_s": round(took.cpu, 3),
                "events": _events(sim.runtime) - events,
                "simulated_per_wall": round(simulated / wall, 1), "byte_identical": identical}


# ---------------------------------------------------------------------------- report
def targets(results: dict) -> dict:
    """Each target of issue 11 with the measured figure and whether it is met."""
    out = {}
    idle = results.get("idle_system")
    if idle:
        figure = idle[-1]["simulated_per_wall"]
        out["idle_per_wall"] = {"target": f">= {TARGETS['idle_per_wall']}", "figure": figure,
                                "met": figure >= TARGETS["idle_per_wall"]}
    longest = results.get("dry_run_longest")
    if longest:
        figure = longest["wall_s"]
        out["long_plan_wall_s"] = {"target": f"<= {TARGETS['long_plan_wall_s']}",
                                   "figure": figure, "met": figure <= TARGETS["long_plan_wall_s"]}
    plans = {p["plan_hours"]: p for p in results.get("stretched_plans", [])}
    if 6 in plans and 72 in plans:
        figure = round(plans[72]["wall_s"] / plans[6]["wall_s"], 2)
        out["plan_72h_over_6h"] = {"target": f"<= {TARGETS['plan_72h_over_6h']}",
                                   "figure": figure, "met": figure <= TARGETS["plan_72h_over_6h"]}
    uart = [u for u in results.get("uart_transfer", [])
            if u["rate_bytes_per_s"] == 10_000 and u["bytes"] == 4 << 20]
    if uart:
        figure = uart[0]["simulated_per_wall"]
        out["uart_10k_per_wall"] = {"target": f">= {TARGETS['uart_10k_per_wall']}",
                                    "figure": figure, "met": figure >= TARGETS["uart_10k_per_wall"]}
    return out


def system_benchmarks(quick: bool, cycles: str | None = None) -> dict:
    size = (256 << 10) if quick else (4 << 20)
    hours = QUICK_PLAN_HOURS if quick else PLAN_HOURS
    out = {
        "cycles": cycles or "settings",
        "stretched_plans": [stretched_plan(h, cycles) for h in hours],
        "idle_system": [idle_system(600 if quick else s, cycles)
                        for s in ((600,) if quick else (3600, 86_400))],
        "uart_transfer": [uart_transfer(size, 10_000, cycles), uart_transfer(size, 40_000, cycles)],
    }
    if not quick:
        out["dry_run_longest"] = longest_sequence_dry_run(cycles)
    out["targets"] = targets(out)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m Ground.bench_system", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="short plans, 256 KiB (for the tests)")
    parser.add_argument("--cycles", choices=("skip", "tick"),
                        help="rate-group cycles: skip idle ones, or run every one "
                             "(default: settings.ini)")
    parser.add_argument("--out", type=Path, default=Path("bench-results"))
    parser.add_argument("--transfer", type=int, metavar="KIB",
                        help="only one RCE -> HBS transfer of KIB kibibytes (for counting its "
                             "instructions under valgrind: BENCHMARKS.md)")
    parser.add_argument("--rate", type=int, default=40_000, help="line rate of --transfer, bytes/s")
    args = parser.parse_args(argv)
    from Ground.bench import machine
    from Ground.build import build
    build(quiet=True)
    if args.transfer is not None:
        if args.transfer <= 0 or args.rate <= 0:
            parser.error("--transfer and --rate must be positive")
        print(json.dumps(uart_transfer(args.transfer << 10, args.rate, args.cycles)))
        return 0
    results = {"machine": machine(), "load_average": os.getloadavg(), "quick": args.quick,
               **system_benchmarks(args.quick, args.cycles)}
    results["load_average_after"] = os.getloadavg()
    suffix = ("-quick" if args.quick else "") + (f"-{args.cycles}" if args.cycles else "")
    path = bench_results.save(results, args.out, f"system{suffix}.json")
    print(json.dumps(results, indent=2))
    print(f"saved {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
