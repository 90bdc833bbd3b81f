"""`check-sequences DICT PATH...`: every sequence under the paths checked against a dictionary
with the dry run's rules (Ground.seqcheck, Ground.dryrun's parser and fprime-seqgen, one run of
it for all the files; Fpy with fprime-fpyc), each problem naming the file and line; with a
baseline (the dictionary on board), which sequences the change breaks and which dictionary
changes break them.
"""
from __future__ import annotations

import re
import tempfile
from pathlib import Path

from Ground.dictionary.diff import Change, diff
from Ground.dictionary.load import Dictionary
from Ground.dictionary.seqgen import compile_all
from Ground.seqcheck import check_lines, compile_fpy

# .seq (fprime-seqgen's language) and Fpy.
SUFFIXES = (".seq", ".fpy")
# A command sequence is a few kilobytes of text; a file far larger is not one.
MAX_SEQUENCE_BYTES = 16 << 20


class InputError(Exception):
    """A path given on the command line cannot be used."""


def find_sequences(paths: list[Path]) -> list[Path]:
    found: list[Path] = []
    for path in paths:
        if not path.exists():
            raise InputError(f"{path}: no such file or directory")
        if path.is_dir():
            matches = sorted(p for p in path.rglob("*") if p.suffix in SUFFIXES and p.is_file())
            if not matches:
                raise InputError(f"{path}: no sequence ({', '.join(SUFFIXES)}) under it")
            found.extend(matches)
        elif path.suffix in SUFFIXES:
            found.append(path)
        else:
            raise InputError(f"{path}: not a sequence file ({', '.join(SUFFIXES)})")
    unique = []
    for p in found:
        if p.resolve() not in {q.resolve() for q in unique}:
            unique.append(p)
    return unique


def check_file(path: Path, dictionary: Dictionary) -> tuple[list[str], list[str]]:
    """(problems, commands used): the dry run's checks, compilation with fprime-seqgen last;
    an Fpy sequence is checked by compiling it with fprime-fpyc."""
    return check_files([path], dictionary)[0]


def check_files(paths: list[Path], dictionary: Dictionary) -> list[tuple[list[str], list[str]]]:
    """check_file of each path, the .seq files the rules accept compiled by one fprime-seqgen
    run for them all (Ground.dictionary.seqgen) rather than one process each."""
    results = [_check_before_compiling(path, dictionary) for path in paths]
    pending = [i for i, (_, _, compile_it) in enumerate(results) if compile_it]
    if pending:
        with tempfile.TemporaryDirectory() as tmp:
            jobs = [(paths[i], Path(tmp) / f"{n}-{paths[i].stem}.bin")
                    for n, i in enumerate(pending)]
            for i, message in zip(pending, compile_all(jobs, dictionary.path)):
                if message is not None:
                    results[i][0].append(_named(paths[i], message))
    return [(problems, used) for problems, used, _ in results]


def _check_before_compiling(path: Path, dictionary: Dictionary) -> tuple[list[str], list[str],
                                                                         bool]:
    """(problems, commands used, whether fprime-seqgen is still to compile it)."""
    try:
        size = path.stat().st_size
    except OSError as error:
        return [f"{path}: cannot read: {error.strerror or error}"], [], False
    if size > MAX_SEQUENCE_BYTES:
        return [f"{path}: {size} bytes: too large for a sequence ({MAX_SEQUENCE_BYTES} at "
                f"most)"], [], False
    if path.suffix == ".fpy":
        return *_check_fpy(path, dictionary), False
    return _check_seq(path, dictionary)


def _check_fpy(path: Path, dictionary: Dictionary) -> tuple[list[str], list[str]]:
    try:
        text = path.read_text()
    except (OSError, UnicodeError) as error:
        return [f"{path}: cannot read: {error}"], []
    # The commands it calls, by their dictionary names (Deployment.instance.COMMAND(...)).
    used = sorted(set(re.findall(r"\b([A-Za-z_]\w*(?:\.[A-Za-z_]\w*){2,})\s*\(", text)))
    with tempfile.TemporaryDirectory() as tmp:
        return compile_fpy(path, dictionary.path, Path(tmp) / f"{path.stem}.bin"), used


def _check_seq(path: Path, dictionary: Dictionary) -> tuple[list[str], list[str], bool]:
    from Ground.dryrun import SequenceInvalid, parse
    try:
        lines = parse(path)
    except SequenceInvalid as error:
        return [_named(path, str(error))], [], False
    except (OSError, UnicodeError, ValueError) as error:
        return [f"{path}: cannot read: {error}"], [], False
    used = sorted({line.mnemonic for line in lines})
    problems = check_lines(path, lines, dictionary.signatures())
    return problems, used, not problems


def _named(path: Path, message: str) -> str:
    return message if str(path) in message else f"{path}: {message}"


def check_sequences(dictionary: Dictionary, paths: list[Path],
                    baseline: Dictionary | None = None) -> dict:
    files = find_sequences(paths)
    changes: list[Change] = diff(baseline, dictionary) if baseline is not None else []
    breaking = [c for c in changes if c.breaking and c.commands]
    checked = check_files(files, dictionary)
    before_change = check_files(files, baseline) if baseline is not None else []
    rows = []
    for n, (path, (problems, used)) in enumerate(zip(files, checked)):
        row = {"path": str(path), "ok": not problems, "problems": problems, "commands": used}
        if baseline is not None:
            before, _ = before_change[n]
            row["valid_before"] = not before
            row["broken_by"] = [c.as_dict() for c in breaking
                                if set(c.commands) & set(used)] if problems else []
        rows.append(row)
    broken = [r for r in rows if not r["ok"]]
    summary = {"checked": len(rows), "ok": len(rows) - len(broken), "broken": len(broken)}
    if baseline is not None:
        summary["broken_by_the_change"] = sum(1 for r in broken if r["valid_before"])
        summary["already_broken"] = sum(1 for r in broken if not r["valid_before"])
    return {"dictionary": str(dictionary.path),
            "baseline": str(baseline.path) if baseline is not None else None,
            "ok": not broken, "summary": summary, "sequences": rows}
