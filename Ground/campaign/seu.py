"""The radiation-fault campaign: SEUs injected into the onboard localization activity, trial
after trial, each outcome classified (Deployment/Sim/faults, Ground/localization_activity.py).

    python -m Ground.campaign seu --trials 10000 [--rate-scale 1000] [--json FILE]
                                  [--scheduler tcp://HOST:PORT] [--seed 1]

What one trial runs: the whole activity of Ground/localization_activity.py — the localizer's
input written by the RCE, the files sent to the HBS in chunks over the 10 KB/s line, two
sandboxed runs with a power cycle of the HBS between them, the comparison, the flag, the result
fetched back, the RCE's validity checks and the estimate moved — in virtual time, with one
site's faults (Deployment/Sim/faults/sites.py) injected at their times. Then the "next use":
what the next boot and the next launch would load and check (the seed, both parameter files,
the installed program). Three things keep 10,000 trials affordable, none of them changing what a
trial computes:
- the scene is small (a 160×120 panorama, ~470 KB to send);
- the localizer's runs are memoised by the bytes they see (Deployment/Sim/faults/run_cache.py):
  a fault that changes an input or the program reaches a real sandboxed run;
- a trial does not re-run the part before its first fault: a fault-free run of the activity
  goes step by step and forks each trial at the step its first fault falls in
  (Ground/campaign/checkpoint.py), the child getting its own copy of the storage. The part
  skipped is exactly what the trial would have run (the simulation is deterministic; the
  campaign's test compares a forked trial with the same trial run from the start).

Each trial is classified (`classify`):
    no_effect            the activity applied exactly the fault-free result, nothing was detected
    repaired             something detected the fault and the activity still applied the right result
                         (Reed-Solomon, a chunk sent again, a frame's CRC, the next launch's repair)
    failed_safely        detected; the activity stopped or the RCE refused the result: the rover
                         kept its estimate, the reason in an event (or the next boot refuses a
                         damaged record)
    undetected_harmless  nothing detected it; the result applied differs from the fault-free one
                         but lies within its reported uncertainty of the truth
    wrong_position       a position applied farther from the truth than its reported uncertainty
"""
from __future__ import annotations

import argparse
import functools
import json
import logging
import math
import os
import shutil
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

OUTCOMES = ("no_effect", "repaired", "failed_safely", "undetected_harmless", "wrong_position")
# Outcomes that mean the campaign itself is wrong, not the system: never expected.
ANOMALIES = ("error", "unsafe", "silent")
WARNING_SEVERITIES = ("WARNING_LO", "WARNING_HI", "FATAL")
DEFAULT_RATE_SCALE = 1000.0
DEFAULT_SEED = 1
DEFAULT_BATCH = 100
SCENE_SEED, SCENE_WIDTH = 0, 160
MAX_WARNINGS_KEPT = 200
CHILD_TIMEOUT_S = 900.0


# ------------------------------------------------------------------------------ workspace
def scratch_root() -> Path:
    """Where trials keep their storage: a tmpfs when there is one (fsync is free there)."""
    shm = Path("/dev/shm")
    return shm if shm.is_dir() and os.access(shm, os.W_OK) else Path(tempfile.gettempdir())


class Workspace:
    """The campaign's folder: the scene (rendered once), the memo of localizer runs."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)

    @property
    def scene_dir(self) -> Path:
        return self.folder / f"scene-{SCENE_SEED}-{SCENE_WIDTH}"

    @property
    def memo_dir(self) -> Path:
        return self.folder / "memo"

    def scene(self):
        from Ground.localization_activity import make_scene
        return make_scene(self.scene_dir, seed=SCENE_SEED, width=SCENE_WIDTH)

# ------------------------------------------------------------------------- one activity
class _Trial:
    """The simulated system, the activity and the launcher's runner, over one storage folder."""

    def __init__(self, ws: Workspace, storage: Path):
        from Deployment.Sim.faults.run_cache import MemoRunner
        from Ground.localization_activity import Activity
        from Ground.simulation import SimulatedSystem
        self.scene = ws.scene()
        self.storage = Path(storage)
        self.sim = SimulatedSystem(self.storage, world=self.scene.world())
        self.activity = Activity(self.sim, self.scene)
        self.runner = MemoRunner(ws.memo_dir, programs_dir=scratch_root())
        self._listener = lambda hbs: setattr(hbs["locLauncher"], "runner", self.runner)
        self.sim.system.boot_listeners.append(self._listener)
        self._listener(self.sim.system.hbs)
        self.activity.prepare()
        self.hbs_params = self._hbs_params_file()
        # What the sandbox can build is probed once per process: before any checkpoint, so no
        # trial pays for it.
        from Components.LocalizerLauncher import sandbox
        sandbox.available_features()

    def _hbs_params_file(self) -> bytes | None:
        try:
            return (self.storage / "Hbs" / "PrmDb.dat").read_bytes()
        except OSError:
            return None

    def release_runner(self) -> None:
        """The trial's injector brings its own runner (a forked child)."""
        self.sim.system.boot_listeners.remove(self._listener)


def _params_check(prm_db, path: Path, expected: dict | None) -> str:
    """How the next boot loads a parameter file: ok, refused (its reason) or differs."""
    from Svc.PrmDb.prm_file import PrmCrcError, PrmFileError
    try:
        records = prm_db.format.decode(path.read_bytes())
    except OSError as error:
        return f"refused: {error.strerror}"
    except PrmCrcError:
        return "refused: CRC"
    except PrmFileError as error:
        return f"refused: {error}"
    loaded = {r.id: r.value for r in records}
    return "ok" if expected is None or loaded == expected else "differs"


def next_use(trial: _Trial) -> dict:
    """What the next boot (seed, parameters) and the next launch (the installed program) would
    find: each "ok", "repaired", or what refuses it."""
    from Components.Mobility.Mobility import SEED_FILE
    from Components.Mobility.seed_store import SeedStore, SeedStoreError
    from Ground.localization_activity import Activity  # noqa: F401 - the activity's module loaded
    system = trial.sim.system
    rce = system.rce
    out = {}
    try:
        stored = SeedStore(trial.storage / "Rce" / SEED_FILE).load()
        out["rce.seed"] = "ok" if stored == rce["mobility"].seed else "differs"
    except SeedStoreError as error:
        out["rce.seed"] = f"refused: {error}"
    out["rce.params"] = _params_check(rce["prmDb"], trial.storage / "Rce" / "PrmDb.dat",
                                      dict(rce["prmDb"].active))
    expected = _decode_or_none(rce["prmDb"], trial.hbs_params) if trial.hbs_params else None
    out["hbs.params"] = _params_check(rce["prmDb"], trial.storage / "Hbs" / "PrmDb.dat", expected)
    if system.hbs is None:
        out["hbs.program"] = "HBS off"
    else:
        outcome = trial.activity._send_and_wait("Hbs.integrity.INTEGRITY_VERIFY_MANIFEST",
                                                ("program/MANIFEST.md5",), 60)
        repaired = any(e.name == "Hbs.integrity.FileRepaired" and e.args[0].startswith("program/")
                       for e in trial.sim.recorder.events[-200:])
        out["hbs.program"] = ("repaired" if repaired else "ok") if outcome == "OK" \
            else f"refused: {outcome}"
    return out


def _decode_or_none(prm_db, data: bytes) -> dict | None:
    try:
        return {r.id: r.value for r in prm_db.format.decode(data)}
    except Exception:  # noqa: BLE001 - a baseline that does not decode compares with nothing
        return None


def evidence(trial: _Trial, record, injector=None, wall_s: float = 0.0) -> dict:
    """What a trial left, for `classify`: JSON-able."""
    from Deployment.Sim.truth import rover_truth  # noqa: F401 - record.after comes from it
    sim = trial.sim
    use = next_use(trial)
    mobility = sim.system.rce["mobility"]
    warnings = [(e.name, e.text) for e in sim.recorder.events if e.severity in WARNING_SEVERITIES]
    applied = sim.recorder.named("Rce.mobility.LocalizationApplied")
    doc = {
        "completed": record.completed, "failed_step": record.failed_step,
        "steps": len(record.steps), "applied": bool(applied), "applied_md5": record.applied_md5,
        "error_m": record.after.get("map_error_m"),
        "estimate_unchanged": all(record.before[k] == record.after[k]
                                  for k in ("site_e", "site_n", "uncertainty_m")),
        "warning_counts": dict(Counter(name for name, _ in warnings)),
        "warnings": warnings[:MAX_WARNINGS_KEPT], "next_use": use,
        "virtual_s": (record.end_us - record.start_us) / 1e6, "wall_s": wall_s,
        "real_runs": trial.runner.real_runs, "memo_hits": trial.runner.hits,
    }
    if applied:
        margin = mobility.paramGet_OPERATOR_MARGIN_M()[0]
        doc["reported_uncertainty_m"] = applied[-1].args[4] - margin
    if injector is not None:
        runner = injector.runner
        doc["real_runs"], doc["memo_hits"] = runner.real_runs, runner.hits
        doc["landed"] = sum(1 for landing in injector.landings if landing.landed)
        doc["landings"] = [[x.site, round(x.time_s, 3), x.landed, x.where]
                           for x in injector.landings[:20]]
        doc["missed"] = [[round(x.time_s, 6), x.where] for x in injector.landings if not x.landed]
    return doc


# --------------------------------------------------------------------------- classifying
def new_warnings(trial_warnings: list, baseline_counts: dict) -> list[list[str]]:
    """The trial's warning events beyond what the fault-free run raised, in order."""
    budget = Counter(baseline_counts)
    out = []
    for name, text in trial_warnings:
        if budget[name] > 0:
            budget[name] -= 1
        else:
            out.append([name, text])
    return out


def classify(ev: dict, baseline: dict) -> tuple[str, str]:
    """(outcome, reason) of one trial against the fault-free run."""
    if "error" in ev:
        return "error", ev["error"]
    new = new_warnings(ev["warnings"], baseline["warning_counts"])
    if len(ev["warnings"]) >= MAX_WARNINGS_KEPT:
        extra = Counter(ev["warning_counts"]) - Counter(baseline["warning_counts"])
        new = new or [[name, "(beyond the events kept)"] for name in extra]
    reason = f"{new[0][0]}: {new[0][1]}" if new else ""
    if ev["applied"]:
        if ev["error_m"] is None or ev["error_m"] > ev["reported_uncertainty_m"]:
            return "wrong_position", (f"applied {ev['error_m']:.3f} m from the truth, reported "
                                      f"uncertainty {ev['reported_uncertainty_m']:.3f} m")
    else:
        if not ev["estimate_unchanged"]:
            return "unsafe", "the estimate changed without a localization applied"
        if not new:
            return "silent", f"the activity stopped at {ev['failed_step'] or 'the end'} without a warning event"
        return "failed_safely", reason
    uses = ev["next_use"]
    if any(value == "differs" for value in uses.values()):
        key = next(k for k, v in uses.items() if v == "differs")
        return "wrong_position", f"the next boot would load a changed {key} undetected"
    refused = [f"{k} {v}" for k, v in uses.items() if v.startswith("refused") or v == "HBS off"]
    if refused:
        return "failed_safely", f"next use: {refused[0]}"
    if new:
        return "repaired", reason
    if ev["applied_md5"] == baseline["applied_md5"]:
        return "no_effect", ""
    return "undetected_harmless", (f"the result applied differs from the fault-free one; "
                                   f"{ev['error_m']:.3f} m from the truth")


# ------------------------------------------------------------------------- the trials
def make_trials(profile, scene, n: int, rate_scale: float, seed: int, sites=None,
                deferred: bool = True) -> list[dict]:
    """Trial i upsets site i mod len(sites); its faults are drawn from (seed, i). With
    `deferred`, storage faults that nothing reads until a later step are applied just before it
    (plan.defer), so that the trial can start there."""
    import numpy as np

    from Deployment.Sim.faults.plan import defer, draw_faults, start_step
    from Deployment.Sim.faults.sites import BY_NAME, SITES
    from Ground.localization_activity import NEXT_USE_TOUCHES, plan as activity_plan, touched, touches
    chosen = [BY_NAME[s] for s in sites] if sites else list(SITES)
    steps = activity_plan(scene)
    by_step = [functools.partial(touches, touched(step)) for step in steps]
    at_end = functools.partial(touches, NEXT_USE_TOUCHES)
    trials = []
    for i in range(n):
        site = chosen[i % len(chosen)]
        plan = draw_faults(profile, site, rate_scale, np.random.default_rng([seed, i]))
        if deferred:
            defer(plan, profile, by_step, at_end)
        trials.append({"index": i, "plan": plan.to_json(), "checkpoint": start_step(plan, profile)})
    return trials


def run_batch(params: dict) -> dict:
    """A Dask task: the trials of one batch, forked from a fault-free run of the activity (or each
    run from the start without the means to fork). Returns their evidence and the baseline's."""
    from Fw import storage
    from Ground.campaign import checkpoint
    ws = Workspace(Path(params["work"]))
    scratch = Path(params["scratch"]) / f"seu-{os.getpid()}-{params['key']}"
    shutil.rmtree(scratch, ignore_errors=True)
    fork = params.get("mode", "fork") == "fork" and checkpoint.available()
    # Thousands of trials: the deployments' warnings go to their events, not to the console.
    previous = logging.root.manager.disable
    logging.disable(logging.WARNING)
    try:
        # The trials' storage is scratch, deleted with the batch: a sync to the disk protects
        # nothing there (the SEU campaign models no power loss; the power-cut campaign does,
        # with durability on). Outcomes do not depend on it: sync only reaches the disk.
        with storage.durability(False):
            if fork:
                return _batch_forked(ws, params["trials"], scratch)
            return _batch_from_start(ws, params["trials"], scratch)
    finally:
        logging.disable(previous)
        shutil.rmtree(scratch, ignore_errors=True)


def _run_trial_steps(trial: _Trial, record, plan, first: int, wall0: float) -> dict:
    from Deployment.Sim.faults.injector import Injector
    from Deployment.Sim.faults.run_cache import MemoRunner
    runner = MemoRunner(trial.runner.cache_dir, programs_dir=trial.runner.programs_dir)
    trial.release_runner()
    injector = Injector(trial.sim.system, plan, runner=runner)
    injector.arm(record.start_us)
    trial.activity.run(on_step=injector.before_step, first=first, record=record)
    injector.apply_deferred(len(trial.activity.steps))
    injector.finish()
    trial.runner = runner
    return evidence(trial, record, injector, wall_s=time.monotonic() - wall0)


def _batch_forked(ws: Workspace, trials: list[dict], scratch: Path) -> dict:
    from Deployment.Sim.faults.plan import Plan
    from Ground.campaign import checkpoint
    wall0 = time.monotonic()
    zygote = _Trial(ws, scratch / "zygote")
    record = zygote.activity.begin()
    by_step: dict[int, list[dict]] = {}
    for t in trials:
        by_step.setdefault(t["checkpoint"], []).append(t)
    results = []
    steps = len(zygote.activity.steps)
    for k in range(steps + 1):
        for t in by_step.pop(k, []):
            plan = Plan.from_json(t["plan"])
            started = time.monotonic()
            ev = checkpoint.run_forked(
                zygote.storage, scratch / f"t{t['index']}",
                lambda: _run_trial_steps(zygote, record, plan, k, started), CHILD_TIMEOUT_S)
            results.append(_trial_record(t, ev, k))
        if k < steps and not zygote.activity.step(record, k):
            raise RuntimeError(f"the fault-free activity failed at step {k} "
                               f"({zygote.activity.steps[k][0]})")
    zygote.activity.end(record)
    baseline = evidence(zygote, record, wall_s=time.monotonic() - wall0)
    return {"baseline": _baseline(baseline), "trials": _classified(results, baseline),
            "mode": "fork", "wall_s": time.monotonic() - wall0}


def _batch_from_start(ws: Workspace, trials: list[dict], scratch: Path) -> dict:
    from Deployment.Sim.faults.plan import Plan
    wall0 = time.monotonic()
    base = _Trial(ws, scratch / "baseline")
    record = base.activity.run()
    baseline = evidence(base, record, wall_s=time.monotonic() - wall0)
    base.sim.system.stop()
    results = []
    for t in trials:
        started = time.monotonic()
        trial = _Trial(ws, scratch / f"t{t['index']}")
        ev = _run_trial_steps(trial, trial.activity.begin(), Plan.from_json(t["plan"]), 0, started)
        trial.sim.system.stop()
        shutil.rmtree(trial.storage, ignore_errors=True)
        results.append(_trial_record(t, ev, 0))
    return {"baseline": _baseline(baseline), "trials": _classified(results, baseline),
            "mode": "from_start", "wall_s": time.monotonic() - wall0}


def _trial_record(t: dict, ev: dict, start_step: int) -> dict:
    plan = t["plan"]
    return {"index": t["index"], "site": plan["site"], "faults": len(plan["faults"]),
            "mean": plan["mean"], "start_step": start_step, "evidence": ev}


def _baseline(ev: dict) -> dict:
    return {k: ev[k] for k in ("applied", "applied_md5", "error_m", "reported_uncertainty_m",
                               "warning_counts", "next_use", "virtual_s", "wall_s") if k in ev}


def _classified(results: list[dict], baseline: dict) -> list[dict]:
    for r in results:
        r["outcome"], r["reason"] = classify(r["evidence"], baseline)
        ev = r["evidence"]
        # Keep what the table and a reader need; the full warning list only where it matters.
        r["landed"] = ev.get("landed", 0)
        r["wall_s"] = round(ev.get("wall_s", 0.0), 3)
        r["real_runs"] = ev.get("real_runs", 0)
        r["error_m"] = ev.get("error_m")
        if r["outcome"] in ("no_effect", "repaired"):
            ev.pop("warnings", None)
    return results


# --------------------------------------------------------------------------- the table
def clopper_pearson_upper(k: int, n: int, confidence: float = 0.95) -> float:
    """One-sided upper bound of a binomial proportion (k successes in n)."""
    if n == 0:
        return 1.0
    if k >= n:
        return 1.0
    if k == 0:
        return 1.0 - (1.0 - confidence) ** (1.0 / n)
    from scipy.stats import beta
    return float(beta.ppf(confidence, k + 1, n - k))


def summarize(records: list[dict], profile, *, rate_scale: float, seed: int) -> dict:
    """The outcome table (per site and in total) and the expected wrong applications per year
    at the paper's rates."""
    from Deployment.Sim.faults import rates
    from Deployment.Sim.faults.sites import SITES
    trials = [t for r in records if "result" in r for t in r["result"]["trials"]]
    failed_batches = [r["key"] for r in records if "error" in r]
    rows = {}
    for site in SITES:
        mine = [t for t in trials if t["site"] == site.name]
        if not mine:
            continue
        counts = Counter(t["outcome"] for t in mine)
        reasons = Counter(t["reason"].split(":")[0] for t in mine if t["outcome"] == "failed_safely")
        rows[site.name] = {
            "what": site.what, "trials": len(mine), "injected": sum(t["faults"] for t in mine),
            "landed": sum(t["landed"] for t in mine),
            **{o: counts.get(o, 0) for o in OUTCOMES + ANOMALIES},
            "failed_safely_by": dict(reasons.most_common(5)),
            "flight_faults_per_activity": profile.flight_faults(site),
            "flight_faults_between_uses": profile.flight_faults_between_uses(
                site, rates.SECONDS_BETWEEN_USES),
            "mean_faults_per_trial": (sum(t["faults"] for t in mine) / len(mine)),
        }
    totals = {o: sum(row[o] for row in rows.values()) for o in OUTCOMES + ANOMALIES}
    totals["injected"] = sum(row["injected"] for row in rows.values())
    totals["landed"] = sum(row["landed"] for row in rows.values())
    flight = flight_estimate(rows, rates.DAYS_PER_YEAR)
    return {
        "trials": len(trials), "rate_scale": rate_scale, "seed": seed,
        "scene": {"seed": SCENE_SEED, "width": SCENE_WIDTH},
        "sites": rows, "totals": totals,
        "wrong_positions_applied": totals["wrong_position"],
        "anomalies": sum(totals[a] for a in ANOMALIES),
        "failed_batches": failed_batches,
        "flight": flight,
        "wrong_examples": [{"index": t["index"], "site": t["site"], "reason": t["reason"]}
                           for t in trials if t["outcome"] == "wrong_position"][:20],
        "cost": {"wall_s_per_trial": (sum(t["wall_s"] for t in trials) / max(1, len(trials))),
                 "real_runs": sum(t["real_runs"] for t in trials)},
    }


def flight_estimate(rows: dict, activities_per_year: float) -> dict:
    """Expected wrong applications per year of daily use at the paper's rates, two ways:
    - per trial: for each site, P(at least one fault there in an activity) × P(wrong | a trial
      with faults there), the latter from the campaign (Clopper-Pearson 95 % upper bound: 0
      of n proves only a bound), summed over the sites (faults at two sites in one activity
      are a second-order term);
    - per fault: each fault given its own chance to end in a wrong application (faults that
      landed in the campaign, 95 % upper bound), times the expected faults per activity; and
      the same with the files that wait in storage between two uses upset during the wait too
      (`flight_faults_between_uses`, a day of exposure at the per-bit rate).
    The point estimate (wrong / trials) is given too."""
    per_site = {}
    point = bound = bound_fault = bound_between = 0.0
    for name, row in rows.items():
        mu = row["flight_faults_per_activity"]
        mu_between = row.get("flight_faults_between_uses", mu)
        p_fault = -math.expm1(-mu)
        wrong, n, landed = row["wrong_position"], row["trials"], row.get("landed", 0)
        upper = clopper_pearson_upper(wrong, n)
        upper_fault = clopper_pearson_upper(wrong, landed) if landed else 1.0
        per_site[name] = {"flight_faults_per_activity": mu, "p_fault_per_activity": p_fault,
                          "wrong": wrong, "trials": n, "landed": landed,
                          "p_wrong_given_fault_upper95": upper,
                          "p_wrong_per_fault_upper95": upper_fault,
                          "wrong_per_year_upper95": p_fault * upper * activities_per_year,
                          "flight_faults_between_uses": mu_between}
        point += p_fault * (wrong / n if n else 0.0)
        bound += p_fault * upper
        bound_fault += mu * upper_fault
        bound_between += mu_between * upper_fault
    return {"activities_per_year": activities_per_year,
            "faults_per_activity": sum(r["flight_faults_per_activity"] for r in rows.values()),
            "wrong_per_year_point": point * activities_per_year,
            "wrong_per_year_upper95": bound * activities_per_year,
            "wrong_per_year_upper95_per_fault": bound_fault * activities_per_year,
            "faults_between_uses": sum(r.get("flight_faults_between_uses",
                                             r["flight_faults_per_activity"]) for r in rows.values()),
            "wrong_per_year_upper95_per_fault_between_uses": bound_between * activities_per_year,
            "per_site": per_site}


def format_table(summary: dict) -> str:
    cols = ("trials", "injected", "no_effect", "repaired", "failed_safely",
            "undetected_harmless", "wrong_position")
    head = f"{'site':<15}" + "".join(f"{c:>20}" if c == "undetected_harmless" else f"{c:>15}"
                                      for c in cols)
    lines = [head]
    for name, row in summary["sites"].items():
        lines.append(f"{name:<15}" + "".join(
            f"{row[c]:>20}" if c == "undetected_harmless" else f"{row[c]:>15}" for c in cols))
    t = summary["totals"]
    lines.append(f"{'total':<15}{summary['trials']:>15}" + "".join(
        f"{t[c]:>20}" if c == "undetected_harmless" else f"{t[c]:>15}" for c in cols[1:]))
    f = summary["flight"]
    lines.append(f"wrong positions applied: {summary['wrong_positions_applied']}; anomalies: "
                 f"{summary['anomalies']}; at the paper's rates {f['faults_per_activity']:.3g} "
                 f"faults per activity, expected wrong applications per year: "
                 f"{f['wrong_per_year_point']:.3g} (95 % upper bound {f['wrong_per_year_upper95']:.3g}"
                 f" per trial, {f['wrong_per_year_upper95_per_fault']:.3g} per fault; "
                 f"{f['wrong_per_year_upper95_per_fault_between_uses']:.3g} per fault with "
                 f"{f['faults_between_uses']:.3g} faults per use counting the day between uses)")
    return "\n".join(lines)


def markdown_table(summary: dict) -> str:
    """The outcome table as BENCHMARKS.md shows it: a row per site, the totals."""
    cols = ("injected", "landed", "no_effect", "repaired", "failed_safely",
            "undetected_harmless", "wrong_position")
    lines = ["| site | what is upset | trials | " + " | ".join(c.replace("_", " ") for c in cols)
             + " | flight faults per activity |",
             "|---|---|" + "---:|" * (len(cols) + 2)]
    for name, row in summary["sites"].items():
        lines.append(f"| `{name}` | {row['what']} | {row['trials']} | "
                     + " | ".join(str(row[c]) for c in cols)
                     + f" | {row['flight_faults_per_activity']:.3g} |")
    t = summary["totals"]
    lines.append(f"| **total** | | **{summary['trials']}** | "
                 + " | ".join(f"**{t[c]}**" for c in cols)
                 + f" | {summary['flight']['faults_per_activity']:.3g} |")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------ the profile
def profile_activity(ws: Workspace, scratch: Path):
    """One fault-free activity with its storage and line sampled: the exposure profile."""
    from Deployment.Sim.faults.profile import ProfileRecorder
    from Fw import storage
    folder = scratch / f"seu-profile-{os.getpid()}"
    shutil.rmtree(folder, ignore_errors=True)
    try:
        with storage.durability(False):   # scratch storage, as in run_batch
            trial = _Trial(ws, folder)
            recorder = ProfileRecorder(trial.sim.system)
            record = trial.activity.run(on_step=recorder.step)
            if not record.completed:
                raise RuntimeError(f"the fault-free activity failed at {record.failed_step}")
            profile = recorder.finish(record)
            trial.sim.system.stop()
        return profile
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def profile_path(results: Path) -> Path:
    return results.with_name(results.name + ".profile.json")


def campaign_profile(ws: Workspace, scratch: Path, results: Path):
    """The exposure profile a campaign's trials are drawn from, kept beside its results file:
    a resumed or extended campaign draws its new trials from the profile its first ones came
    from (not from a profile of code changed since), and a resume with nothing left to run
    runs no activity. A new results file (none there yet) gets a profile made anew."""
    from Deployment.Sim.faults.profile import Profile
    path = profile_path(results)
    if results.is_file():
        try:
            return Profile.from_json(json.loads(path.read_text()))
        except (OSError, ValueError, KeyError, TypeError):
            pass                         # none kept (or unreadable): made again below
    profile = profile_activity(ws, scratch)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(profile.to_json()))
    os.replace(tmp, path)
    return profile


# ------------------------------------------------------------------------------------ CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--trials", type=int, required=True, help="number of trials (>= 1)")
    parser.add_argument("--rate-scale", type=float, default=DEFAULT_RATE_SCALE,
                        help=f"the paper's rates times this (default {DEFAULT_RATE_SCALE:g}; 1 = flight)")
    parser.add_argument("--json", type=Path, help="write the outcome table here")
    parser.add_argument("--markdown", type=Path, help="write the outcome table as Markdown here")
    parser.add_argument("--scheduler", help="an existing Dask scheduler, tcp://HOST:PORT "
                        "(default: a LocalCluster on this machine)")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster workers (default 2)")
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED, help="campaign seed (default 1)")
    parser.add_argument("--batch", type=int, default=DEFAULT_BATCH,
                        help=f"trials per Dask task (default {DEFAULT_BATCH})")
    parser.add_argument("--sites", help="comma-separated fault sites (default: all)")
    parser.add_argument("--work", type=Path, default=Path("bench-results/seu"),
                        help="campaign folder: scene, memo, results (default bench-results/seu)")
    parser.add_argument("--results", type=Path, help="JSON-lines results file (resumed; the exposure profile "
                        "its trials come from kept beside it, <results>.profile.json); default "
                        "<work>/trials-s<seed>-k<scale>[-<sites>].jsonl")
    parser.add_argument("--from-start", action="store_true",
                        help="run every trial from the start (no forked checkpoints)")
    parser.add_argument("--no-progress", action="store_true")


def check_arguments(args) -> str | None:
    from Deployment.Sim.faults.sites import BY_NAME
    if args.trials < 1:
        return "--trials must be at least 1"
    if not (math.isfinite(args.rate_scale) and args.rate_scale > 0):
        return "--rate-scale must be a positive number"
    if args.batch < 1 or args.workers < 1:
        return "--batch and --workers must be at least 1"
    if args.sites:
        unknown = [s for s in args.sites.split(",") if s not in BY_NAME]
        if unknown:
            return f"unknown fault site {unknown[0]!r} (known: {', '.join(BY_NAME)})"
    if args.scheduler and not args.scheduler.startswith(("tcp://", "tls://", "inproc://")):
        return f"--scheduler must be an address like tcp://HOST:PORT, got {args.scheduler!r}"
    return None


def run(args) -> int:
    from Ground.campaign.runner import CampaignError, Trial, run_campaign
    problem = check_arguments(args)
    if problem:
        print(f"seu: {problem}", file=sys.stderr)
        return 2
    ws = Workspace(args.work)
    ws.folder.mkdir(parents=True, exist_ok=True)
    scratch = scratch_root()
    ws.scene()
    started = time.monotonic()
    sites = args.sites.split(",") if args.sites else None
    # Trial i is the same in every campaign of this seed, scale and sites: a batch's key names
    # its trials, so a campaign can be extended (10,000 after 2,000) and resumed.
    tag = f"s{args.seed}-k{args.rate_scale:g}" + (f"-{args.sites}" if sites else "")
    results = args.results or ws.folder / f"trials-{tag}.jsonl"
    profile = campaign_profile(ws, scratch, results)
    trials = make_trials(profile, ws.scene(), args.trials, args.rate_scale, args.seed, sites,
                         deferred=not args.from_start)
    mode = "from_start" if args.from_start else "fork"
    batches = [Trial(f"{tag}-{mode}-{i:06d}-{min(i + args.batch, len(trials)):06d}", {
        "key": f"{i:06d}", "work": str(ws.folder.resolve()), "scratch": str(scratch),
        "mode": mode, "trials": trials[i:i + args.batch]}) for i in range(0, len(trials), args.batch)]
    try:
        outcome = run_campaign(run_batch, batches, results=results, scheduler=args.scheduler,
                               workers=args.workers, progress=not args.no_progress, label="batches")
    except CampaignError as error:
        print(f"seu: {error}", file=sys.stderr)
        return 2
    summary = summarize(outcome.records, profile, rate_scale=args.rate_scale, seed=args.seed)
    summary["wall_s"] = time.monotonic() - started
    summary["workers"] = outcome.workers
    summary["results"] = str(results)
    summary["profile"] = {"duration_s": profile.duration_s,
                          "flight_faults_per_activity": profile.flight_table()}
    print(format_table(summary))
    print(f"{summary['trials']} trials in {summary['wall_s']:.0f} s on {outcome.workers} workers "
          f"({outcome.ran} batches run now); results {results}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(summary, indent=1, sort_keys=True) + "\n")
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(markdown_table(summary))
    bench = Path("bench-results")
    bench.mkdir(exist_ok=True)
    (bench / "seu_campaign.json").write_text(json.dumps(summary, indent=1, sort_keys=True) + "\n")
    if outcome.failed or summary["anomalies"]:
        return 1
    return 0
