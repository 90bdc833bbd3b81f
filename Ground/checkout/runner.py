"""Runs the checkout's multi-sol plan on the simulated RCE + HBS + 10 KB/s line + world in
virtual time, commanded as the ground commands it: the plan's sequences (Sequences/
multisol_*.seq, onboard_gl.seq) compiled with fprime-seqgen, uplinked into the RCE's storage
and run by Rce.cmdSeq at their times of sol. Every metre of the drive is sampled with the truth
beside the flight software's own numbers (Deployment/Sim/scenarios.py's sampling).

The plan's timeline plays the part of the rover's master sequence (Fig. 18): sol N's drive at
10:00 LMST, with onboard localization the activity at 15:30 LMST, the night in between. A drive
that ends in NO_PATH ends the plan: the rover waits for the ground.

Time: by default the hours in which nothing happens (the rest of the morning, the afternoon
before the localization, the night) are skipped: at each activity the flight clock's time of sol
(Mobility's and the world's, one MarsClock) is re-anchored to the activity's hour, so the sun
and the input's time of sol are those of the plan, and the rover drives at 1 m/s (the figures
depend on the steps, not the speed). `realistic=True` waits the hours out and drives at the
rover's 0.04 m/s: the same plan, ~74 h of virtual time (idle rate-group cycles skipped).
"""
from __future__ import annotations

import shutil
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from Ground.checkout import plan as plan_mod
from Ground.checkout.activity import ActivityResult, _command, run_onboard_gl

SEQ_FOLDER = "seq"


@dataclass
class SolRecord:
    sol: int
    drive_response: str
    drive_m: float
    drive_start_s: float
    drive_end_s: float
    uncertainty_end_of_drive_m: float
    map_error_end_of_drive_m: float | None
    no_path: list | None
    activity: ActivityResult | None = None


@dataclass
class PlanRun:
    name: str
    realistic_time: bool
    with_localization: bool
    shadow: bool
    spec: dict
    sols: list[SolRecord]
    samples: list                          # Deployment.Sim.scenarios.Sample, every metre
    commands: dict                         # completed / failed, by mnemonic
    completed_all: bool
    distance_m: float
    virtual_s: float
    wall_s: float
    hbs_boots: int
    errors: list = field(default_factory=list)

    def to_json(self) -> dict:
        doc = asdict(self)
        return doc


def anchor_clock(mobility, world, sol: int, lmst_h: float):
    """Re-anchors the flight clock of mobility and the world at sol `sol` (1-based), `lmst_h`,
    now (the plan skips the hours between activities); returns the new clock."""
    from Components.Mobility.solar import MarsClock
    now = mobility.getTime()
    clock = MarsClock(epoch_s=now.seconds + now.useconds / 1e6, sol_at_epoch=sol - 1,
                      lmst_at_epoch_h=lmst_h)
    mobility.clock = world.clock = clock
    return clock


def compile_plan_sequences(out: Path, names: list[str]) -> dict[str, tuple[Path, list]]:
    """fprime-seqgen of each plan sequence (checked against the dictionary first)."""
    from Ground.build import build, dictionary_path
    from Ground.dryrun import compile_sequence, parse, validate
    build(quiet=True)
    dictionary = dictionary_path("Sim")
    out.mkdir(parents=True, exist_ok=True)
    compiled = {}
    for name in names:
        source = plan_mod.SEQUENCES / f"{name}.seq"
        lines = parse(source)
        validate(source, lines, dictionary)
        binary = out / f"{name}.bin"
        compile_sequence(source, dictionary, binary)
        compiled[name] = (binary, lines)
    return compiled


def plan_sequences(spec) -> list[str]:
    return ["multisol_start", *[f"multisol_sol{s}" for s in range(1, spec.sols + 1)], "onboard_gl"]


class PlanRunner:
    def __init__(self, spec, world, storage: Path, *, with_localization: bool,
                 shadow: bool = False, compiled=None, progress=None, navcam_width: int = 320,
                 realistic: bool = False):
        from Deployment.Sim.scenarios import Scenario
        from Ground.timeline import Timeline
        self.spec, self.world = spec, world
        self.with_localization, self.shadow = with_localization, shadow
        self.progress = progress
        self.realistic = realistic
        name = "with onboard localization" if with_localization else "without onboard localization"
        self.name = name + (" (shadow mode)" if shadow else "")
        self.scenario = Scenario(self.name, plan_mod.sim_world(spec, world), storage,
                                 seed=spec.seed, realistic=realistic)
        self.sim = self.scenario.sim
        self.system = self.sim.system
        self.rce = storage / "Rce"
        self._tmp = None
        if compiled is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="checkout-seq-")
            compiled = compile_plan_sequences(Path(self._tmp.name), plan_sequences(spec))
        self.compiled = compiled
        # The uplink: the plan's sequences, the map package and the zones.
        for seq, (binary, _) in compiled.items():
            (self.rce / SEQ_FOLDER).mkdir(parents=True, exist_ok=True)
            shutil.copyfile(binary, self.rce / SEQ_FOLDER / binary.name)
        (self.rce / "maps").mkdir(parents=True, exist_ok=True)
        shutil.copyfile(world.map_path, self.rce / "maps" / "site.cmap")
        plan_mod.write_zones(self.rce / "zones" / "plan.json", spec)
        self.timeline = Timeline(self.sim, [])
        # One clock for the flight software and the world (the sun the NavCam renders with).
        self.clock = self.scenario.mobility.clock
        self.system.world.clock = self.clock
        # The ground's settings for this plan: the panorama's size (the checkout's images are
        # 320x240 to keep the render cheap; the compression benchmark reports the flight size).
        for param, value in (("Rce.navCam.WIDTH_PRM_SET", navcam_width),
                             ("Rce.navCam.HEIGHT_PRM_SET", navcam_width * 3 // 4),
                             ("Rce.mobility.SHADOW_MODE_PRM_SET", shadow)):
            assert self.scenario.command(param, value) == "OK", param

    def close(self) -> None:
        if self._tmp is not None:
            self._tmp.cleanup()

    def _at(self, sol: int, lmst_h: float) -> None:
        """Brings the plan to sol `sol` (1-based) at `lmst_h`: waits (realistic), or re-anchors
        the flight clock there now."""
        now = self.scenario.mobility.getTime()
        now_s = now.seconds + now.useconds / 1e6
        if self.realistic:
            wait = self.clock.time_of(sol - 1, lmst_h) - now_s
            if wait > 0:
                self.sim.run(wait)
            return
        self.clock = anchor_clock(self.scenario.mobility, self.system.world, sol, lmst_h)

    def run_sequence(self, name: str, limit_s: float) -> str:
        binary, lines = self.compiled[name]
        first = len(self.timeline.steps)
        self.timeline.lines.extend(lines)
        response = _command(self.sim, "Rce.cmdSeq.CS_RUN", f"/{SEQ_FOLDER}/{binary.name}", "BLOCK",
                            limit_s=limit_s)
        self.sim.run(2)
        del self.timeline.lines[len(self.timeline.steps):]
        assert len(self.timeline.lines) >= first
        return response

    def _tick(self, label: str, done: int) -> None:
        if self.progress is not None:
            self.progress(self.name, label, done)

    def run(self) -> PlanRun:
        from Deployment.Sim.truth import rover_truth
        wall = time.perf_counter()
        sols: list[SolRecord] = []
        errors = []
        response = self.run_sequence("multisol_start", 600)
        if response != "OK":
            errors.append(f"multisol_start: {response}")
        step = 0
        for sol in range(1, self.spec.sols + 1):
            if errors:
                break
            self.scenario.sol = sol
            self._at(sol, plan_mod.DRIVE_START_LMST_H)
            self._tick(f"sol {sol} drive", step)
            start_m, start_s = self.scenario.mobility.travelled_m, self.timeline.now_s()
            events_before = len(self.sim.recorder.events)
            response = self.run_sequence(f"multisol_sol{sol}", 6 * 3600)
            no_path = [e.args for e in self.sim.recorder.events[events_before:]
                       if e.name.endswith("mobility.NO_PATH")]
            truth = rover_truth(self.system)
            record = SolRecord(sol, response, round(self.scenario.mobility.travelled_m - start_m, 3),
                               round(start_s, 3), round(self.timeline.now_s(), 3),
                               truth["uncertainty_m"], truth["map_error_m"],
                               no_path[0] if no_path else None)
            sols.append(record)
            step += 1
            if response != "OK":
                errors.append(f"sol {sol} drive: {response}" + (" (NO_PATH)" if no_path else ""))
                break
            if self.with_localization:
                self._at(sol, plan_mod.GL_LMST_H)
                self._tick(f"sol {sol} localization", step)
                binary, lines = self.compiled["onboard_gl"]
                record.activity = run_onboard_gl(self.sim, f"/{SEQ_FOLDER}/{binary.name}",
                                                 self.timeline, lines, sol=sol)
                if record.activity.response != "OK":
                    errors.append(f"sol {sol} onboard localization: {record.activity.response}")
            step += 1
        self._tick("done", 2 * self.spec.sols)
        completed, failed = {}, {}
        for s in self.timeline.steps:
            target = completed if s.response == "OK" else failed
            target[s.mnemonic] = target.get(s.mnemonic, 0) + 1
        samples = self.scenario.samples
        return PlanRun(
            name=self.name, realistic_time=self.realistic,
            with_localization=self.with_localization, shadow=self.shadow,
            spec=asdict(self.spec), sols=sols, samples=samples,
            commands={"completed": sum(completed.values()), "failed": sum(failed.values()),
                      "completed_by_command": completed, "failed_by_command": failed,
                      "not_completed": [s.mnemonic for s in self.timeline.steps
                                        if s.response is None]},
            completed_all=not errors and not failed,
            distance_m=round(self.scenario.mobility.travelled_m, 3),
            virtual_s=round(self.timeline.now_s(), 3), wall_s=round(time.perf_counter() - wall, 3),
            hbs_boots=self.system.hbs_boots, errors=errors)


def run_plan(spec, world, storage: Path, *, with_localization: bool, shadow: bool = False,
             compiled=None, progress=None, navcam_width: int = 320,
             realistic: bool = False) -> PlanRun:
    runner = PlanRunner(spec, world, storage, with_localization=with_localization, shadow=shadow,
                        compiled=compiled, progress=progress, navcam_width=navcam_width,
                        realistic=realistic)
    try:
        return runner.run()
    finally:
        runner.close()
        runner.system.stop()


def uncertainty_covers_truth(run: PlanRun) -> bool:
    """Every applied localization put the estimate within its reported uncertainty of the
    truth (the margin included, as the flight software reports it)."""
    for sol in run.sols:
        a = sol.activity
        if a is None or not a.applied:
            continue
        error = a.after.get("map_error_m")
        if error is None or error > a.after["uncertainty_m"]:
            return False
    return True


def sols_to_reach(run: PlanRun) -> int | None:
    """Sols of driving the plan needed to reach its last waypoint (None: it did not)."""
    if run.completed_all or all(s.drive_response == "OK" for s in run.sols) and \
            len(run.sols) == run.spec["sols"]:
        return len(run.sols)
    return None

