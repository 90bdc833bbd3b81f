"""The integration suite again, with the GDS's legacy `fprime` framing.

The fprime_test_api plugin holds one GDS connection per pytest session, so the second
framing runs in its own pytest process. (The live checkout, tests/test_checkout_live.py, is not an
integration test of this folder: it starts its own GDS, `Ground.checkout --gds`, with the default
framing.)
"""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_integration_suite_passes_with_fprime_framing():
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", "0",
         "tests/integration", "--fsw-framing", "fprime"],
        cwd=ROOT, capture_output=True, text=True, timeout=600)
    tail = "\n".join(result.stdout.splitlines()[-15:])
    assert result.returncode == 0, f"fprime-framing integration run failed:\n{tail}\n{result.stderr[-2000:]}"
    assert " passed" in tail and "failed" not in tail
