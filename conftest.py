"""Project-wide pytest options and markers (declared here so that every test folder can read them)."""
import signal

import pytest

# Benchmarks' quick modes and long localizer runs: marked `bench`, so that a developer's quick
# loop can leave them out (`-m "not bench"`); the default run includes them, in quick mode only
# (a full benchmark is a command of its own, never a test).
BENCH_FILES = ("test_bench",)

# The integration tests share one GDS session (a session fixture): one worker runs them all.
ONE_GDS_SESSION = "tests/integration/"


def pytest_addoption(parser):
    parser.addoption("--fsw-framing", default="space-packet-space-data-link",
                     choices=("space-packet-space-data-link", "fprime"),
                     help="framing of the integration tests' ground link")


def pytest_configure(config):
    # A pytest-xdist worker starts with SIGINT ignored, and so does a run started in the background
    # (a shell's `&`, nohup, some CI runners); every program a test starts would inherit that, and a
    # follower such as `fprime-cli events` would outlive the SIGINT that ends it (Ctrl-C in a
    # terminal). Tests start programs as a terminal would.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    config.addinivalue_line(
        "markers", "bench: a benchmark's quick mode or a long localizer run (deselect with "
                   "-m 'not bench'; the default run includes them)")


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.name.startswith(BENCH_FILES):
            item.add_marker(pytest.mark.bench)


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    """pytest-xdist's per-file distribution (a file's module fixtures are made once), with the
    integration folder as one unit (its GDS session is started once)."""
    from xdist.scheduler import LoadFileScheduling

    class ByFileOneGdsSession(LoadFileScheduling):
        def _split_scope(self, nodeid: str) -> str:
            if nodeid.startswith(ONE_GDS_SESSION):
                return ONE_GDS_SESSION
            return super()._split_scope(nodeid)

    return ByFileOneGdsSession(config, log)
