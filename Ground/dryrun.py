"""Sequence dry run: validate a .seq against the dictionary, then run it in virtual time
against the simulated system (RCE + HBS + serial line) and print its timeline.

    python -m Ground.dryrun Sequences/checkout.seq [--json report.json|-] [--stage SRC=DEST]
                            [--link-rate 40000] [--timeout-s 60] [--progress|--no-progress]
                            [--idle-cycles skip|tick] [--stage-dir SRC=DEST] [--world FILE]

Every command and argument is checked first (unknown command, wrong argument count or type,
out-of-range value: an error naming the line) and nothing runs if one is wrong. The sequence
is then compiled with fprime-seqgen against the merged dictionary the GDS uses, placed in the
RCE's storage and started with Rce.cmdSeq.CS_RUN, as the ground would. Exit status: 0 if
every command completed, 1 if one failed or timed out, 2 if the sequence is invalid or an
input cannot be used (a one-line error naming it: the sequence not a UTF-8 text file, a bad
option value, a plan beyond --max-days, a --stage destination outside the RCE's storage).
"""
from __future__ import annotations

import argparse
import datetime
import functools
import json
import logging
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from Fw import storage
from Fw.runtime import DEFAULT_EPOCH_S, US_PER_S
from Fw.types import SerializationError
from Ground.build import BuildError, build, dictionary_path

SYSTEM = "Sim"

# A .seq larger than this is not a sequence anyone wrote by hand or by a planning tool.
MAX_SEQUENCE_BYTES = 1 << 20
# How much plan a dry run simulates at most (--max-days): a plan, not a calendar.
DEFAULT_MAX_DAYS = 10.0


class SequenceInvalid(Exception):
    """The sequence does not check against the dictionary; the message lists every problem."""


class InputError(Exception):
    """A file or an option the dry run cannot use; the message is one line naming it."""


@dataclass
class Line:
    number: int           # 1-based line in the .seq file
    relative: bool
    seconds: int
    useconds: int
    mnemonic: str
    args: list


# ---------------------------------------------------------------------- validation
@functools.lru_cache(maxsize=1)
def _sequence_parser():
    """The GDS's sequence parser, made once: building its grammar costs several times parsing
    a sequence (it keeps no state between files)."""
    from fprime_gds.common.parsers.lark_seq_parser import LarkSeqFileParser
    return LarkSeqFileParser()


def parse(path: Path) -> list[Line]:
    """Parses with the GDS's own sequence grammar (as fprime-seqgen does)."""
    from fprime_gds.common.data_types.exceptions import GseControllerParsingException
    from fprime_gds.common.models.common.command import Descriptor
    lines = []
    try:
        for index, descriptor, secs, usecs, mnemonic, args in _sequence_parser().parse(str(path)):
            relative = descriptor == Descriptor.RELATIVE
            lines.append(Line(index + 1, relative, secs, usecs, mnemonic, list(args)))
    except GseControllerParsingException as error:
        raise SequenceInvalid(error.getMsg()) from None
    return lines


def validate(path: Path, lines: list[Line], dictionary: Path) -> None:
    """Checks every line against the dictionary and the model's argument types."""
    from fprime_gds.common.loaders.cmd_json_loader import CmdJsonLoader
    from Deployment.Sim.system import COMPOSES
    from Ground.commands import command_table
    from Ground.seqcheck import Signature, check_lines
    names = CmdJsonLoader(str(dictionary)).get_name_dict(None)
    table = {name: Signature(name, command.opcode, tuple(command.spec.args))
             for name, command in command_table(COMPOSES).items() if name in names}

    def same_opcode(command: Signature) -> str | None:
        listed = names[command.name].get_op_code()
        if listed != command.opcode:
            return (f"{command.name} has opcode 0x{listed:x} in the dictionary but "
                    f"0x{command.opcode:x} in the model: rebuild")
        return None

    problems = check_lines(path, lines, table, consistency=same_opcode)
    if problems:
        raise SequenceInvalid("\n".join(problems))


def compile_sequence(source: Path, dictionary: Path, output: Path) -> None:
    seqgen = Path(sys.executable).parent / "fprime-seqgen"
    result = subprocess.run([str(seqgen), "--dictionary", str(dictionary), str(source),
                             str(output)], capture_output=True, text=True)
    if result.returncode != 0:
        raise SequenceInvalid("fprime-seqgen: " + (result.stderr or result.stdout).strip())


# ----------------------------------------------------------------------------- run
class Progress:
    """A one-line progress bar on stderr; with no total (an Fpy sequence's commands are known
    only as they are sent), a count."""

    def __init__(self, enabled: bool, total: int | None):
        self.enabled, self.total, self.last = enabled, total, 0.0

    def update(self, done: int, virtual_s: float, final: bool = False) -> None:
        if not self.enabled or (not final and time.monotonic() - self.last < 0.1):
            return
        self.last = time.monotonic()
        if self.total is None:
            sys.stderr.write(f"\r{done} commands  t+{virtual_s:,.1f} s")
        else:
            width = 30
            filled = int(width * done / max(1, self.total))
            sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{self.total} "
                             f"commands  t+{virtual_s:,.1f} s")
        if final:
            sys.stderr.write("\n")
        sys.stderr.flush()


def run(binary: Path, lines: list[Line], *, link_rate: int | None, timeout_s: float,
        stage: list[tuple[Path, str]], progress: bool, idle_cycles: str | None = None,
        observe=None, world: Path | None = None) -> dict:
    from Ground.simulation import SimulatedSystem
    from Ground.timeline import Timeline
    wall_start = time.perf_counter()
    # The timeline shows every event; the deployments' console logger would repeat them.
    logging.getLogger("fsw.events").setLevel(logging.CRITICAL + 1)
    with tempfile.TemporaryDirectory(prefix="dryrun-") as tmp:
        # Staged before the system starts: what was in the RCE's storage at boot (a seed in
        # mobility/seed.json is loaded at start, as after a ground localization).
        rce_storage = Path(tmp) / "Rce"
        for src, dest in stage + [(binary, f"seq/{binary.name}")]:
            # The deployment's own rule: DEST lands inside the RCE's storage, or nowhere.
            target = storage.resolve(rce_storage, dest)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, target)
        sim_world, clock = _world(world)
        sim = SimulatedSystem(Path(tmp), link_rate=link_rate, idle_cycles=idle_cycles,
                              world=sim_world)
        if clock is not None:
            sim.system.rce["mobility"].clock = clock      # the flight clock agrees with the world's
        sim.system.rce["cmdSeq"].configure(timeout_s=timeout_s)
        timeline = Timeline(sim, lines)
        sim.run(1)  # let both deployments finish starting up
        sim.command("Rce.cmdSeq.CS_RUN", f"/seq/{binary.name}", "BLOCK")
        limit = timeline.now_s() + _longest_plan_s(lines, timeout_s, sim.runtime.epoch_us)
        bar = Progress(progress, len(lines))
        run_plan(sim, timeline, limit, bar)
        bar.update(timeline.completed, timeline.now_s(), final=True)
        sim.run(2)  # let the last events come down
        report = without_scratch_paths(timeline.report(binary.stem, time.perf_counter() -
                                                        wall_start), tmp)
        report["events_processed"] = sim.runtime.events_processed
        if observe is not None:
            observe(sim)   # e.g. a test reading the decoded telemetry before the run is gone
        return report


def without_scratch_paths(report: dict, scratch: str) -> dict:
    """Event texts name files under the run's scratch folder: shown as <storage>, so a report
    reads (and compares) the same from run to run."""
    def clean(item):
        if isinstance(item, dict):
            return {key: clean(value) for key, value in item.items()}
        if isinstance(item, list):
            return [clean(value) for value in item]
        return item.replace(scratch, "<storage>") if isinstance(item, str) else item
    return clean(report)


# Looks at the progress bar (only when it is shown) over the longest the plan can take.
PROGRESS_STEPS = 200


def run_plan(sim, timeline, limit_s: float, bar: Progress) -> None:
    """Runs until the sequence is done or the limit passes, then on to the next whole second
    (the timeline's resolution): a run costs what happens in it, not one step per second."""
    runtime = sim.runtime
    limit_us = math.ceil(limit_s) * US_PER_S
    step_us = max(US_PER_S, (limit_us - runtime.now_us) // PROGRESS_STEPS)
    while timeline.finished is None and runtime.now_us < limit_us:
        slice_us = limit_us - runtime.now_us
        if bar.enabled:
            slice_us = min(slice_us, step_us)
        runtime.run_until_event(timeline.done, slice_us)
        bar.update(timeline.completed, timeline.now_s())
    end_us = (runtime.now_us // US_PER_S + 1) * US_PER_S
    if timeline.finished is not None and end_us > runtime.now_us:
        runtime.run_until(end_us)


def _world(path: Path | None):
    """The simulated world of a --world file (Ground/checkout/stage.py writes one)."""
    if path is None:
        return None, None
    from Ground.checkout.stage import load_world
    try:
        return load_world(path)
    except ValueError as error:
        raise SequenceInvalid(f"--world {error}") from None


def _longest_plan_s(lines: list[Line], timeout_s: float, epoch_us: int) -> float:
    """The longest the plan can take: its waits (or absolute times) plus a timeout a command."""
    margin = (timeout_s + 5) * (len(lines) + 1)
    waits = sum(line.seconds + line.useconds / US_PER_S for line in lines if line.relative)
    absolute = [line.seconds + line.useconds / US_PER_S - epoch_us / US_PER_S
                for line in lines if not line.relative]
    return max([waits] + absolute) + margin


SHORT = {"FATAL": "FATAL", "WARNING_HI": "WARN_H", "WARNING_LO": "WARN_L", "COMMAND": "CMD",
         "ACTIVITY_HI": "ACT_H", "ACTIVITY_LO": "ACT_L", "DIAGNOSTIC": "DIAG"}


def print_timeline(report: dict, out=None) -> None:
    out = out or sys.stdout
    print(f"Dry run of {report['sequence']}: {report['result']} "
          f"(t+{report['simulated_s']:,.1f} s simulated in {report['wall_s']:.2f} s)", file=out)
    for e in report["before"]:
        print(f"before the sequence: {e['t']:.3f} {SHORT[e['severity']]:<6} {e['name']}: "
              f"{e['text']}", file=out)
    print(f"{'line':>4}  {'sent':>10}  {'done':>10}  {'link':>8}  result  command", file=out)
    for c in report["commands"]:
        sent = f"{c['sent_s']:10.3f}" if c["sent_s"] is not None else " " * 10
        done = f"{c['completed_s']:10.3f}" if c["completed_s"] is not None else "         -"
        args = " ".join(repr(a) if isinstance(a, str) else str(a) for a in c["args"])
        print(f"{c['line']:>4}  {sent}  {done}  {c['link_busy_s']:7.2f}s  "
              f"{(c['response'] or 'TIMEOUT?'):<6}  {c['mnemonic']} {args}".rstrip(), file=out)
        for e in c["events"]:
            print(f"{'':>4}  {e['t']:10.3f}  {'':10}  {'':8}  {SHORT[e['severity']]:<6}  "
                  f"  {e['name']}: {e['text']}", file=out)
    for n in report.get("not_run", []):
        print(f"{n['line']:>4}  {'not run':>10}  {'':10}  {'':8}  {'':6}  {n['mnemonic']}", file=out)
    busy = report["link_busy_s"]
    print(f"serial line busy: RCE->HBS {busy['rce_to_hbs']:.2f} s, HBS->RCE "
          f"{busy['hbs_to_rce'] or 0:.2f} s at {report['link_rate_bytes_per_s']:,} B/s", file=out)


# ----------------------------------------------------------------------------- inputs
def check_sequence_file(path: Path) -> None:
    """InputError unless `path` is a regular file of UTF-8 text of a sane size."""
    try:
        data = storage.read_regular_file(path, MAX_SEQUENCE_BYTES)
    except storage.NotRegularFile as error:
        raise InputError(f"{path}: not a sequence file ({error.kind})") from None
    except storage.FileTooLarge as error:
        raise InputError(f"{path}: {error}") from None
    except OSError as error:
        raise InputError(f"{path}: {error.strerror or error}") from None
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        column = error.start - (data.rfind(b"\n", 0, error.start) + 1) + 1
        raise InputError(f"{path}:{line}:{column}: not UTF-8 text (byte "
                         f"0x{data[error.start]:02x}); save the sequence as UTF-8") from None


def check_plan_length(path: Path, lines: list[Line], timeout_s: float, max_days: float) -> None:
    """InputError if the plan reaches further than the dry run simulates (it would run on
    for that long, printing nothing)."""
    horizon = max_days * 86_400
    if timeout_s > horizon:
        raise InputError(f"--timeout-s {timeout_s:g} is longer than the {max_days:g} days a "
                         f"dry run simulates (see --max-days)")
    elapsed = 0.0
    for line in lines:
        at = line.seconds + line.useconds / US_PER_S
        if line.relative:
            elapsed += at
            beyond = elapsed
        else:
            beyond = at - DEFAULT_EPOCH_S
        if beyond + timeout_s > horizon:
            when = (f"absolute time {_utc(at)}" if not line.relative
                    else f"relative waits adding up to {elapsed / 86_400:,.1f} days")
            raise InputError(f"{path}:{line.number}: {when} is beyond what a dry run "
                             f"simulates ({max_days:g} days from {_utc(DEFAULT_EPOCH_S)}; "
                             f"see --max-days)")


def _utc(seconds: float) -> str:
    try:
        moment = datetime.datetime.fromtimestamp(seconds, datetime.timezone.utc)
    except (OverflowError, OSError, ValueError):
        return f"{seconds:.0f} s after 1970"
    return moment.strftime("%Y-%jT%H:%M:%S")


def dry_run(source: Path, *, link_rate: int | None = None, timeout_s: float = 60.0,
            stage: list[tuple[Path, str]] | None = None, progress: bool = False,
            max_days: float = DEFAULT_MAX_DAYS, idle_cycles: str | None = None,
            observe=None, world: Path | None = None) -> dict:
    """Validates, compiles and runs a sequence (see the module); `observe(sim)` is called with
    the SimulatedSystem at the end of the run."""
    build(quiet=True)
    dictionary = dictionary_path(SYSTEM)
    if not source.exists():
        raise SequenceInvalid(f"{source}: no such sequence file")
    check_sequence_file(source)
    if source.suffix == ".fpy":
        from Ground import fpy_dryrun
        return fpy_dryrun.dry_run(source, dictionary, SequenceInvalid, link_rate=link_rate,
                                  timeout_s=timeout_s, stage=stage or [], progress=progress,
                                  limit_s=max_days * 86_400.0)
    lines = parse(source)
    check_plan_length(source, lines, timeout_s, max_days)
    validate(source, lines, dictionary)
    with tempfile.TemporaryDirectory() as tmp:
        binary = Path(tmp) / f"{source.stem}.bin"
        compile_sequence(source, dictionary, binary)
        return run(binary, lines, link_rate=link_rate, timeout_s=timeout_s, stage=stage or [],
                   progress=progress, idle_cycles=idle_cycles, observe=observe, world=world)


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line (the option and what is wrong), exit status 2."""

    def error(self, message: str):
        raise InputError(message)


def _positive_seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r}: give a positive, finite number of seconds")
    return value


def _positive(kind):
    def convert(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"{text!r}: give a positive, finite number")
        return value
    return convert


def _stage_item(item: str) -> tuple[Path, str]:
    src, sep, dest = item.partition("=")
    if not sep or not dest or not src:
        raise InputError(f"--stage {item!r}: give a file and its destination, SRC=DEST")
    if not Path(src).is_file():
        raise InputError(f"--stage {item!r}: {src} is not a regular file")
    try:
        storage.normalize(dest)
    except storage.PathRejected as error:
        raise InputError(f"--stage {item!r}: {dest} cannot be in the RCE's storage: "
                         f"{error}") from None
    return Path(src), dest


def _stage_dir_item(item: str) -> list[tuple[Path, str]]:
    """Every file under a local folder, staged under DEST with its relative path."""
    src, sep, dest = item.partition("=")
    if not sep or not dest or not src:
        raise InputError(f"--stage-dir {item!r}: give a folder and its destination, SRC=DEST")
    if not Path(src).is_dir():
        raise InputError(f"--stage-dir {item!r}: {src} is not a folder")
    return [_stage_item(f"{path}={dest.rstrip('/')}/{path.relative_to(src).as_posix()}")
            for path in sorted(Path(src).rglob("*")) if path.is_file()]


def _check_report_path(name: str) -> None:
    """Before the run, not after it: a report that cannot be written is known at once."""
    path = Path(name)
    if path.is_dir():
        raise InputError(f"--json {name}: is a directory")
    folder = path.parent
    if not folder.is_dir():
        raise InputError(f"--json {name}: no folder {folder}")
    if not os.access(folder, os.W_OK):
        raise InputError(f"--json {name}: folder {folder} is not writable")


def _write_report(name: str, report: dict) -> None:
    path = Path(name)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        tmp.write_text(json.dumps(report, indent=2))
        os.replace(tmp, path)
    except OSError as error:
        tmp.unlink(missing_ok=True)
        raise InputError(f"--json {name}: {error.strerror or error}") from None


def main(argv: list[str] | None = None) -> int:
    parser = _Parser(prog="python -m Ground.dryrun", description=__doc__,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sequence", type=Path)
    parser.add_argument("--json", help="write the report as JSON to this file ('-': stdout)")
    parser.add_argument("--link-rate", type=_positive(int),
                        help="serial line rate in bytes/s (default: settings)")
    parser.add_argument("--timeout-s", type=_positive_seconds, default=60.0,
                        help="per-command timeout")
    parser.add_argument("--max-days", type=_positive(float), default=DEFAULT_MAX_DAYS,
                        help=f"longest plan simulated (default {DEFAULT_MAX_DAYS:g} days)")
    parser.add_argument("--stage", action="append", default=[], metavar="SRC=DEST",
                        help="copy a local file into the RCE's storage before the run")
    parser.add_argument("--stage-dir", action="append", default=[], metavar="SRC=DEST",
                        help="copy a local folder's files into the RCE's storage under DEST")
    parser.add_argument("--world", type=Path, metavar="FILE",
                        help="the simulated world (terrain, rover pose, time of sol) the NavCam "
                             "images: a file of `python -m Ground.checkout.stage DIR`")
    parser.add_argument("--idle-cycles", choices=("skip", "tick"),
                        help="rate-group cycles with nothing to do: skip them (fast) or run "
                             "every one (tick by tick); the timeline is the same (default: "
                             "settings.ini)")
    bar = parser.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_true", default=None)
    bar.add_argument("--no-progress", dest="progress", action="store_false")
    try:
        args = parser.parse_args(argv)
        progress = sys.stderr.isatty() if args.progress is None else args.progress
        stage = [_stage_item(item) for item in args.stage]
        for item in args.stage_dir:
            stage.extend(_stage_dir_item(item))
        if args.json and args.json != "-":
            _check_report_path(args.json)
        report = dry_run(args.sequence, link_rate=args.link_rate, timeout_s=args.timeout_s,
                         stage=stage, progress=progress, max_days=args.max_days,
                         idle_cycles=args.idle_cycles, world=args.world)
        if args.json == "-":
            print(json.dumps(report, indent=2))
        else:
            print_timeline(report)
            if args.json:
                _write_report(args.json, report)
    except InputError as error:
        print(f"{parser.prog}: error: {error}", file=sys.stderr)
        return 2
    except SequenceInvalid as error:
        print(f"invalid sequence, nothing was run:\n{error}", file=sys.stderr)
        return 2
    except BuildError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
