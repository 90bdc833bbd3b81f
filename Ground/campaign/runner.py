"""Runs a campaign of seeded trials as Dask tasks, with incremental results and resume.

    outcome = run_campaign(trial_fn, trials, results=Path("bench-results/seu.jsonl"))

Every trial is a `Trial(key, params)`: `trial_fn(params) -> dict` must be a module-level function
(Dask pickles it by reference) and deterministic in its params (they carry the seed). Results are
appended to a JSON-lines file as each trial finishes, one flushed and fsynced line per trial, so an
interrupted campaign resumes where it stopped: trials whose key is already in the file are not run
again. A torn last line (the process killed mid-write) is dropped on resume.

The cluster is a `LocalCluster` on this machine (loopback only) by default, or an existing Dask
cluster given by its scheduler address (`tcp://HOST:PORT`); the task's module must then be
importable on the scheduler and the workers too.
"""
from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

from Ground.progress import Progress


# The LocalCluster's worker processes are forked from a forkserver that has imported Dask once,
# instead of each spawned interpreter importing it again (about 1 s of CPU per worker); the
# forkserver stays up for the process's later campaigns. Each worker is still a fresh process
# (the trial function's modules imported in it), given the caller's sys.path and folder.
WORKER_START = {"distributed.worker.multiprocessing-method": "forkserver"}


class CampaignError(Exception):
    """A campaign cannot run: bad results file, unreachable scheduler, duplicate trial keys."""


@dataclass(frozen=True)
class Trial:
    key: str
    params: dict = field(default_factory=dict)


@dataclass
class CampaignOutcome:
    records: list[dict]          # one per trial, in the order of the trials given
    ran: int                     # trials run by this call (the rest came from the results file)
    failed: int                  # trials whose function raised (their record has "error")
    wall_s: float
    workers: int


def load_results(path: Path) -> dict[str, dict]:
    """The records already in a results file, by key; drops a torn final line (and truncates it)."""
    if not path.exists():
        return {}
    if not path.is_file():
        raise CampaignError(f"results file {path} is not a regular file")
    data = path.read_bytes()
    records: dict[str, dict] = {}
    good_end = 0
    offset = 0
    for line in data.splitlines(keepends=True):
        offset += len(line)
        if not line.endswith(b"\n"):
            break                          # torn by an interruption: run that trial again
        try:
            record = json.loads(line)
        except ValueError as error:
            raise CampaignError(f"results file {path}: malformed line at byte {offset - len(line)}: "
                                f"{error}") from None
        if not isinstance(record, dict) or not isinstance(record.get("key"), str):
            raise CampaignError(f"results file {path}: a line at byte {offset - len(line)} has no key")
        records[record["key"]] = record
        good_end = offset
    if good_end != len(data):
        with open(path, "r+b") as handle:
            handle.truncate(good_end)
    return records


class _ResultsFile:
    def __init__(self, path: Path):
        path.parent.mkdir(parents=True, exist_ok=True)
        self.handle = open(path, "ab")

    def append(self, record: dict) -> None:
        self.handle.write(json.dumps(record, sort_keys=True).encode() + b"\n")
        self.handle.flush()
        os.fsync(self.handle.fileno())

    def close(self) -> None:
        self.handle.close()


def _client(scheduler: str | None, workers: int):
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="5s"), None
        except (OSError, TimeoutError) as error:
            raise CampaignError(f"cannot reach the Dask scheduler {scheduler}: {error}") from None
    import warnings

    import dask
    with warnings.catch_warnings(), dask.config.set(WORKER_START):
        # No dashboard; the scheduler's health endpoint (loopback) takes another port when
        # 8787 is taken, e.g. by a second campaign, and says so: nothing to tell the user.
        warnings.filterwarnings("ignore", message="Port 8787 is already in use")
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, host="127.0.0.1", memory_limit="8GiB")
    return Client(cluster), cluster


def _guarded(fn: Callable[[dict], dict], key: str, params: dict) -> dict:
    """Runs one trial on a worker; an exception becomes a record instead of failing the campaign."""
    try:
        return {"key": key, "params": params, "result": fn(params)}
    except Exception as error:  # noqa: BLE001 - one bad trial must not stop ten thousand others
        return {"key": key, "params": params, "error": f"{type(error).__name__}: {error}"}


def run_campaign(fn: Callable[[dict], dict], trials: Iterable[Trial], *, results: Path,
                 scheduler: str | None = None, workers: int = 2, progress: bool = False,
                 label: str = "trials") -> CampaignOutcome:
    trials = list(trials)
    keys = [t.key for t in trials]
    if len(set(keys)) != len(keys):
        raise CampaignError("trial keys must be unique")
    started = time.monotonic()
    done = load_results(Path(results))
    todo = [t for t in trials if t.key not in done]
    bar = Progress(progress, len(trials), label)
    bar.update(len(trials) - len(todo))
    failed = 0
    n_workers = 0
    if todo:
        from distributed import as_completed

        client, cluster = _client(scheduler, workers)
        out = _ResultsFile(Path(results))
        try:
            n_workers = len(client.scheduler_info().get("workers", {}))
            futures = [client.submit(_guarded, fn, t.key, t.params, pure=False) for t in todo]
            finished = len(trials) - len(todo)
            for _future, record in as_completed(futures, with_results=True):
                out.append(record)
                done[record["key"]] = record
                finished += 1
                bar.update(finished)
        finally:
            out.close()
            client.close()
            if cluster is not None:
                cluster.close()
    bar.update(len(trials), final=True)
    records = [done[k] for k in keys]
    failed = sum(1 for r in records if "error" in r)
    return CampaignOutcome(records=records, ran=len(todo), failed=failed,
                           wall_s=time.monotonic() - started, workers=n_workers)
