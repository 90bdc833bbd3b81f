"""Trials that start from a checkpoint of a running simulation: a fork of the process.

A trial whose first fault comes at step k of the activity would run steps 0..k-1 exactly as the
fault-free run does (the simulation is deterministic). So one fault-free run (the "zygote") goes
step by step, and at each step forks the trials whose first fault is in it: each child has the
whole simulation in memory as it stands, and its own copy of the storage under the same path —
it enters a private mount namespace and binds the copy over the storage root, and the files the
zygote held open are opened again there — so what it writes never reaches the zygote or
another trial. The child runs the rest of the activity with
its faults and hands its evidence back as JSON through a pipe.

Needs CAP_SYS_ADMIN (mount namespaces), as the HBS's sandbox does; `available()` says whether
this process has it (without it a campaign runs each trial from the start).
"""
from __future__ import annotations

import ctypes
import fcntl
import functools
import json
import os
import select
import shutil
import signal
import subprocess
import time
import traceback
from pathlib import Path
from typing import Callable

CLONE_NEWNS = 0x00020000
MS_BIND = 0x1000
MS_REC = 0x4000
MS_PRIVATE = 0x40000
PR_SET_PDEATHSIG = 1
_libc = ctypes.CDLL(None, use_errno=True)


class CheckpointError(Exception):
    pass


def _check(result: int, what: str) -> None:
    if result != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"{what}: {os.strerror(err)}")


def private_storage(storage_root: Path, copy: Path) -> None:
    """In this (forked) process only: `storage_root` shows `copy`'s content from now on."""
    _check(_libc.unshare(CLONE_NEWNS), "unshare(CLONE_NEWNS)")
    _check(_libc.mount(None, b"/", None, ctypes.c_ulong(MS_REC | MS_PRIVATE), None),
           "make the mounts private")
    _check(_libc.mount(str(copy).encode(), str(storage_root).encode(), None,
                       ctypes.c_ulong(MS_BIND | MS_REC), None), f"bind {copy}")


@functools.lru_cache(maxsize=1)
def available() -> bool:
    """Whether this process can give a forked child its own storage (tried in a child)."""
    probe = Path(f"/tmp/.seu-probe-{os.getpid()}")
    (probe / "root").mkdir(parents=True, exist_ok=True)
    (probe / "copy").mkdir(exist_ok=True)
    (probe / "copy" / "marker").write_text("copy")
    try:
        pid = os.fork()
        if pid == 0:
            try:
                private_storage(probe / "root", probe / "copy")
                os._exit(0 if (probe / "root" / "marker").is_file() else 1)
            except BaseException:  # noqa: BLE001 - a child must never return into the parent's code
                os._exit(1)
        _, status = os.waitpid(pid, 0)
        return os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0 \
            and not (probe / "root" / "marker").exists()
    finally:
        shutil.rmtree(probe, ignore_errors=True)


def open_files_under(root: Path) -> dict[int, str]:
    """This process's open file descriptors that lead into `root`, and their paths."""
    root = os.path.realpath(root)
    out = {}
    for fd in os.listdir("/proc/self/fd"):
        try:
            target = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            continue
        if target == root or target.startswith(root + os.sep):
            out[int(fd)] = target
    return out


def repoint(files: dict[int, str]) -> None:
    """In a child with its own storage: the descriptors it inherited into the zygote's files
    are opened again by name (now the child's copies), with their flags and offsets, under the
    same numbers, so that what the child reads and writes through them is its own."""
    for fd, path in files.items():
        if path.endswith(" (deleted)"):
            raise CheckpointError(f"an open file was removed at the checkpoint: {path}")
        flags = fcntl.fcntl(fd, fcntl.F_GETFL)
        offset = os.lseek(fd, 0, os.SEEK_CUR)
        new = os.open(path, flags & (os.O_ACCMODE | os.O_APPEND) | os.O_CLOEXEC)
        os.lseek(new, offset, os.SEEK_SET)
        os.dup2(new, fd, inheritable=not fcntl.fcntl(fd, fcntl.F_GETFD) & fcntl.FD_CLOEXEC)
        os.close(new)


def copy_storage(source: Path, target: Path) -> None:
    """A copy of a storage tree with its files' modes and times (the HBS's sender identifies a
    file by its size and mtime): `cp -a` when there is one (12 ms of CPU for the ~165 small
    files of a trial's storage, against 22 ms for shutil.copytree); copytree otherwise."""
    cp = shutil.which("cp")
    if cp is not None:
        done = subprocess.run([cp, "-a", "--", str(source), str(target)],
                              stdin=subprocess.DEVNULL, capture_output=True)
        if done.returncode == 0:
            return
        shutil.rmtree(target, ignore_errors=True)
    shutil.copytree(source, target, symlinks=True)


def run_forked(storage_root: Path, scratch: Path, work: Callable[[], dict],
               timeout_s: float = 900.0) -> dict:
    """Runs `work()` in a child with its own copy of `storage_root`; its JSON-able result, or
    {"error": ...} if it raised, died or took longer than `timeout_s` (wall clock)."""
    scratch = Path(scratch)
    shutil.rmtree(scratch, ignore_errors=True)
    scratch.mkdir(parents=True)
    copy = scratch / "storage"
    copy_storage(storage_root, copy)
    read_end, write_end = os.pipe()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:
        os.close(read_end)
        # A trial never outlives its batch: a stopped campaign (its Dask worker gone) ends it.
        _libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent:
            os._exit(1)
        try:
            inherited = open_files_under(storage_root)
            private_storage(storage_root, copy)
            repoint(inherited)
            payload = {"result": work()}
        except BaseException as error:  # noqa: BLE001 - reported to the parent, never raised here
            payload = {"error": f"{type(error).__name__}: {error}",
                       "traceback": traceback.format_exc()[-4000:]}
        try:
            data = json.dumps(payload).encode()
        except (TypeError, ValueError) as error:
            data = json.dumps({"error": f"result not JSON: {error}"}).encode()
        view = memoryview(data)
        while view:
            view = view[os.write(write_end, view):]
        os.close(write_end)
        os._exit(0)
    os.close(write_end)
    chunks, deadline = [], time.monotonic() + timeout_s
    try:
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                os.kill(pid, signal.SIGKILL)
                chunks = [json.dumps({"error": f"the trial took more than {timeout_s} s"}).encode()]
                break
            ready, _, _ = select.select([read_end], [], [], min(left, 5.0))
            if ready:
                data = os.read(read_end, 1 << 16)
                if not data:
                    break
                chunks.append(data)
    finally:
        os.close(read_end)
        _, status = os.waitpid(pid, 0)
        shutil.rmtree(scratch, ignore_errors=True)
    try:
        payload = json.loads(b"".join(chunks))
    except ValueError:
        return {"error": f"the trial's process ended without a result (status {status})"}
    if "error" in payload:
        return payload
    return payload["result"]
