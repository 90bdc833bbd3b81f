"""The radiation-fault campaign (issue 15): the onboard localization judged against the truth,
trials forked from a checkpoint equal to trials run from the start, the classification, the
quick campaign on a LocalCluster, and the power-cut test with a few kills."""
from __future__ import annotations

import json
import math
import os
import shutil

import pytest

from Deployment.Sim.faults.profile import ProfileRecorder
from Ground.campaign import seu
from Ground.campaign.__main__ import main


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    """The campaign's folder (the scene rendered once, the memo of localizer runs)."""
    ws = seu.Workspace(tmp_path_factory.mktemp("seu-work"))
    ws.scene()
    return ws


@pytest.fixture(scope="module")
def profile(workspace, tmp_path_factory):
    """A fault-free activity, its exposure profile and its evidence."""
    trial = seu._Trial(workspace, tmp_path_factory.mktemp("seu-profile") / "storage")
    recorder = ProfileRecorder(trial.sim.system)
    record = trial.activity.run(on_step=recorder.step)
    ev = seu.evidence(trial, record)
    trial.sim.system.stop()
    return recorder.finish(record), record, ev


def test_the_fault_free_activity_applies_a_position_within_its_uncertainty(profile):
    prof, record, ev = profile
    assert record.completed and [s.outcome for s in record.steps] == ["OK"] * len(record.steps)
    # The rover's estimate, judged against the truth: ~18 m off before, within the localizer's
    # reported uncertainty after; the next boot and launch find every record intact.
    assert record.before["map_error_m"] > 10
    assert ev["applied"] and ev["error_m"] < ev["reported_uncertainty_m"] < 1.0
    assert record.after["uncertainty_m"] == pytest.approx(ev["reported_uncertainty_m"] + 0.5)
    assert ev["next_use"] == {"rce.seed": "ok", "rce.params": "ok", "hbs.params": "ok",
                              "hbs.program": "ok"}
    # Its exposure: every storage site holds files, the line carried the ~470 KB sent.
    flight = prof.flight_table()
    assert all(value > 0 for value in flight.values()), flight
    assert 400_000 < sum(s.bytes for s in prof.line if s.direction == "up") < 700_000
    assert prof.steps_named("Hbs.locLauncher.LOC_RUN")[0].end_s - \
        prof.steps_named("Hbs.locLauncher.LOC_RUN")[0].start_s == pytest.approx(32.25, abs=0.3)


FORK_SITES = ["hbs.input", "rce.images", "rce.seed", "line"]


@pytest.fixture(scope="module")
def forked_and_exact(workspace, profile, tmp_path_factory):
    """The same trials twice, one per site of FORK_SITES (each the trial a one-site campaign of
    seed 11 makes first): forked at their checkpoint with deferred storage faults, in one batch,
    and run from the start with every fault at its own time, in another. Read only."""
    prof = profile[0]
    scene = workspace.scene()
    forked, exact = [], []
    for j, site in enumerate(FORK_SITES):
        for trials, deferred in ((forked, True), (exact, False)):
            trial = seu.make_trials(prof, scene, 1, 1000, 11, [site], deferred=deferred)[0]
            trials.append({**trial, "index": j})
    scratch = tmp_path_factory.mktemp("seu-fork")
    a = seu.run_batch({"key": "f", "work": str(workspace.folder), "scratch": str(scratch),
                       "mode": "fork", "trials": forked})
    b = seu.run_batch({"key": "s", "work": str(workspace.folder), "scratch": str(scratch),
                       "mode": "from_start", "trials": exact})
    return forked, a, b


@pytest.mark.parametrize("site", FORK_SITES)
def test_forked_and_deferred_trials_equal_trials_run_from_the_start(forked_and_exact, site):
    forked, a, b = forked_and_exact
    j = FORK_SITES.index(site)
    assert forked[j]["checkpoint"] > 0
    assert a["mode"] == "fork" and b["mode"] == "from_start"
    # A forked batch lists its trials in the order of their checkpoints: found by index.
    (x,), (y,) = ([t for t in batch["trials"] if t["index"] == j] for batch in (a, b))
    assert x["site"] == y["site"] == site
    assert (x["outcome"], x["reason"]) == (y["outcome"], y["reason"])
    for key in ("applied", "applied_md5", "error_m", "warning_counts", "next_use", "missed", "landed"):
        assert x["evidence"].get(key) == y["evidence"].get(key), key


def test_a_batch_judges_its_trials_as_with_durable_storage_and_a_plain_copy(workspace, profile,
                                                                            tmp_path, monkeypatch):
    """What makes a batch cheaper (its scratch storage not synced to the disk, each forked
    trial's storage copied by cp) changes no trial: the same trials judged the same way with
    every sync made and the storage copied by shutil.copytree."""
    import contextlib

    from Fw import storage
    from Ground.campaign import checkpoint
    trials = seu.make_trials(profile[0], workspace.scene(), 3, 1000, 5,
                             ["hbs.program", "boot.slow", "rce.results"])
    params = {"work": str(workspace.folder), "scratch": str(tmp_path), "mode": "fork",
              "trials": trials}
    fast = seu.run_batch({**params, "key": "fast"})
    syncs = []
    real_fsync = os.fsync
    with monkeypatch.context() as patch:
        patch.setattr(storage, "durability", lambda on: contextlib.nullcontext())
        patch.setattr(storage.os, "fsync", lambda fd: (syncs.append(fd), real_fsync(fd)))
        patch.setattr(checkpoint, "copy_storage",
                      lambda source, target: shutil.copytree(source, target, symlinks=True))
        plain = seu.run_batch({**params, "key": "plain"})
    assert syncs, "the plain batch synced nothing: durability was not on"
    assert [t["start_step"] for t in fast["trials"]] == [t["start_step"] for t in plain["trials"]]
    for x, y in zip(fast["trials"], plain["trials"]):
        assert (x["index"], x["outcome"], x["reason"]) == (y["index"], y["outcome"], y["reason"])
        for key in ("applied", "applied_md5", "error_m", "warnings", "warning_counts",
                    "next_use", "missed", "landed", "landings"):
            assert x["evidence"].get(key) == y["evidence"].get(key), (x["site"], key)
    assert fast["baseline"]["applied_md5"] == plain["baseline"]["applied_md5"]


def evidence(**changes) -> dict:
    ev = {"completed": True, "failed_step": "", "applied": True, "applied_md5": "m",
          "error_m": 0.08, "reported_uncertainty_m": 0.3, "estimate_unchanged": False,
          "warnings": [], "warning_counts": {},
          "next_use": {"rce.seed": "ok", "rce.params": "ok", "hbs.params": "ok", "hbs.program": "ok"}}
    ev.update(changes)
    return ev


BASELINE = {"applied_md5": "m", "warning_counts": {"Hbs.x.Usual": 1}}


@pytest.mark.parametrize("changes,outcome", [
    ({}, "no_effect"),
    ({"warnings": [["Hbs.x.Usual", "as always"]], "warning_counts": {"Hbs.x.Usual": 1}}, "no_effect"),
    ({"warnings": [["Hbs.integrity.FileRepaired", "repaired"]]}, "repaired"),
    ({"applied_md5": "other"}, "undetected_harmless"),
    ({"error_m": 0.5}, "wrong_position"),
    ({"applied": False, "estimate_unchanged": True, "failed_step": "LOC_RUN",
      "warnings": [["Hbs.locLauncher.RunFailed", "TIMEOUT"]]}, "failed_safely"),
    ({"next_use": {"rce.seed": "refused: checksum", "rce.params": "ok"}}, "failed_safely"),
    ({"next_use": {"rce.seed": "differs"}}, "wrong_position"),
    ({"applied": False, "estimate_unchanged": True}, "silent"),
    ({"applied": False, "estimate_unchanged": False}, "unsafe"),
    ({"error": "boom"}, "error"),
])
def test_each_outcome_is_told_from_the_evidence(changes, outcome):
    assert seu.classify(evidence(**changes), BASELINE)[0] == outcome


def test_the_flight_estimate_bounds_what_zero_wrong_positions_allow():
    rows = {"a": {"flight_faults_per_activity": 0.1, "wrong_position": 0, "trials": 500},
            "b": {"flight_faults_per_activity": 1e-6, "wrong_position": 0, "trials": 500}}
    flight = seu.flight_estimate(rows, 365.25)
    assert flight["wrong_per_year_point"] == 0
    upper = 1 - 0.05 ** (1 / 500)                   # 0 wrong in 500: the rule of three, exactly
    p_fault = (1 - math.exp(-0.1)) + (1 - math.exp(-1e-6))
    assert flight["wrong_per_year_upper95"] == pytest.approx(365.25 * upper * p_fault)
    assert seu.clopper_pearson_upper(3, 10) == pytest.approx(0.6066, abs=1e-3)


@pytest.mark.bench
def test_the_quick_campaign_runs_on_a_local_cluster_and_writes_its_table(workspace, tmp_path, capsys):
    out = tmp_path / "seu.json"
    markdown = tmp_path / "seu.md"
    # Two trials a site, in two batches: every site's row, both batches' results combined.
    status = main(["seu", "--trials", "40", "--batch", "20", "--work", str(workspace.folder),
                   "--json", str(out), "--markdown", str(markdown), "--no-progress"])
    printed = capsys.readouterr().out
    table = json.loads(out.read_text())
    assert status == 0, printed
    assert table["trials"] == 40 and table["wrong_positions_applied"] == 0 and table["anomalies"] == 0
    assert len(table["sites"]) == 20
    totals = table["totals"]
    assert sum(totals[o] for o in seu.OUTCOMES) == 40
    assert totals["injected"] >= 40 and totals["failed_safely"] > 0 and totals["repaired"] > 0
    for name, row in table["sites"].items():
        assert row["trials"] >= 2 and sum(row[o] for o in seu.OUTCOMES) == row["trials"], name
    assert table["flight"]["wrong_per_year_point"] == 0
    assert "wrong positions applied: 0" in printed
    rows = markdown.read_text().splitlines()
    assert len(rows) == 2 + 20 + 1 and rows[-1].startswith("| **total** | | **40** |")
    # Resumed: a second call finds every trial in the results file, and the profile they were
    # drawn from beside it; the same table again.
    again = tmp_path / "again.json"
    assert main(["seu", "--trials", "40", "--batch", "20", "--work", str(workspace.folder),
                 "--json", str(again), "--no-progress"]) == 0
    assert "(0 batches run now)" in capsys.readouterr().out
    resumed = json.loads(again.read_text())
    assert (resumed["sites"], resumed["totals"], resumed["flight"], resumed["profile"]) == \
        (table["sites"], table["totals"], table["flight"], table["profile"])


@pytest.mark.parametrize("argv,message", [
    (["seu", "--trials", "0"], "--trials must be at least 1"),
    (["seu", "--trials", "5", "--rate-scale", "-1"], "--rate-scale must be a positive number"),
    (["seu", "--trials", "5", "--sites", "hbs.nowhere"], "unknown fault site 'hbs.nowhere'"),
    (["seu", "--trials", "5", "--scheduler", "127.0.0.1:8786"], "--scheduler must be an address"),
    (["power-cut", "--kills", "0"], "--kills must be at least 1"),
])
def test_bad_arguments_are_refused_with_the_reason(argv, message, capsys):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_power_cuts_leave_every_record_old_or_new_and_loadable(tmp_path):
    from Ground.campaign.powercut import RECORDS, run_kills
    summary = run_kills(6, seed=3, folder=tmp_path / "cut")
    assert summary["ok"], summary["failures"]
    for record in RECORDS:
        counts = summary["records"][record]
        assert counts.get("bad", 0) == 0 and counts.get("old", 0) + counts.get("new", 0) == 6
    # Each restart loaded the seed and the parameters the kill left, and verified the result.
    assert summary["restarts"].get("seed:loaded", 0) == 6
    assert summary["restarts"].get("params:loaded", 0) == 6
    assert summary["restarts"].get("seed:refused", 0) == 0
    assert sum(summary["killed_while_writing"].values()) == 6
    shutil.rmtree(tmp_path / "cut", ignore_errors=True)


def test_a_stopped_power_cut_reports_the_kills_judged_so_far(tmp_path, monkeypatch):
    """Ctrl-C (or SIGTERM) after two kills: the two are judged and reported, nothing left running."""
    import Ground.progress
    from Ground.campaign import powercut

    class StopAfterTwo(Ground.progress.Progress):
        def update(self, done, suffix="", final=False):
            if done == 2 and not final:
                raise KeyboardInterrupt
    monkeypatch.setattr(Ground.progress, "Progress", StopAfterTwo)
    summary = powercut.run_kills(50, seed=4, folder=tmp_path / "cut")
    assert summary["interrupted"] and summary["requested"] == 50 and summary["kills"] == 2
    assert summary["ok"], summary["failures"]
    assert all(sum(summary["records"][r].values()) == 2 for r in powercut.RECORDS)
    assert "2 kills (stopped early, of 50 asked)" in powercut.format_summary(summary)
    assert not (tmp_path / "cut").exists()
