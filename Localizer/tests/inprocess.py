"""``python -m MODULE ARGS`` run inside the test process, for the tests of command-line errors."""
import contextlib
import io
import runpy
import subprocess
import sys
import warnings


def python_m(args: list[str]) -> subprocess.CompletedProcess:
    """``python -m ARGS`` run in this process, as ``python -m`` runs it (the module executed as
    ``__main__``, its ``sys.exit`` status caught): the same code path as a real process without a new
    interpreter's start-up. The tests keep real processes for what only they show (start-up, a closed
    pipe, a successful run as written)."""
    out, err = io.StringIO(), io.StringIO()
    saved_argv = sys.argv
    sys.argv = [args[0], *args[1:]]
    status = 0
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
            # runpy warns that an already imported module is executed again as __main__ (python -m
            # never has it imported); that is the point here
            warnings.simplefilter("ignore", RuntimeWarning)
            try:
                runpy.run_module(args[0], run_name="__main__", alter_sys=True)
            except SystemExit as exc:
                status = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        sys.argv = saved_argv
    return subprocess.CompletedProcess(["python", "-m", *args], status, out.getvalue(), err.getvalue())
