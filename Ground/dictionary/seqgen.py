"""fprime-seqgen over many sequences in one process.

The fprime-seqgen command compiles one sequence per run, and most of each run is starting
Python and importing fprime-gds (about half a CPU second). A check of a whole library (or the
exerciser's set-up sequences) compiles them all in one child process instead, with the function
the command itself runs (fprime_gds.common.tools.seqgen.generateSequence, which its module
offers for this use), the command's default time base, and the message the command prints
when a sequence does not compile. A child process, not this one, so that fprime-gds's
loaders run as they do under the command, apart from whatever this process has loaded.

    compile_all([(source, output), ...], dictionary) -> [None | message, ...]
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parents[2]
ANY_TIME_BASE = 0xFFFF      # fprime-seqgen's default (no --timebase): TB_DONT_CARE


def compile_all(jobs: list[tuple[Path, Path]], dictionary: Path) -> list[str | None]:
    """Compiles each (source, output) against the dictionary; for each, None (the binary is
    written) or what fprime-seqgen says about it, as Ground.dryrun.compile_sequence words it
    ("fprime-seqgen: ...")."""
    if not jobs:
        return []
    # This module of this checkout, whatever the working directory holds.
    child = (f"import sys; sys.path.insert(0, {str(PROJECT_ROOT)!r}); "
             f"from Ground.dictionary.seqgen import serve; sys.exit(serve(sys.argv[1:]))")
    result = subprocess.run(
        [sys.executable, "-c", child, str(dictionary)],
        input=json.dumps([[str(source), str(output)] for source, output in jobs]),
        capture_output=True, text=True)
    try:
        answers = json.loads(result.stdout)
        if result.returncode != 0 or len(answers) != len(jobs):
            raise ValueError
    except ValueError:
        # The child itself failed (fprime-gds not importable, say): every sequence with it.
        problem = (result.stderr or result.stdout).strip() or f"exited {result.returncode}"
        return [f"fprime-seqgen: {problem}"] * len(jobs)
    return [None if ok else f"fprime-seqgen: {message}" for ok, message in answers]


def _compile_one(source: str, output: str, dictionary: str) -> tuple[bool, str]:
    """(compiled, what the command would have printed: stderr, else stdout)."""
    import contextlib
    import io
    import traceback
    from fprime_gds.common.tools.seqgen import SeqGenException, generateSequence
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            generateSequence(source, output, dictionary, ANY_TIME_BASE)
            return True, ""
        except SeqGenException as error:
            print(error.getMsg())            # what the command prints before exiting 1
        except Exception:                    # noqa: BLE001 - the command's traceback
            traceback.print_exc()
    return False, (err.getvalue() or out.getvalue()).strip()


def serve(argv: list[str]) -> int:
    (dictionary,) = argv
    jobs = json.loads(sys.stdin.read())
    answers = [_compile_one(source, output, dictionary) for source, output in jobs]
    sys.stdout.write(json.dumps(answers))
    return 0
