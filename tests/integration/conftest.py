"""Integration tests against the real fprime-gds and the Python system (RCE + HBS).

A session fixture starts `fprime-gds -n` on loopback with the merged Sim dictionary and the
system process (`build-artifacts/Sim/bin/Sim`: the RCE linked to the GDS, the HBS behind it
over the simulated serial line), then points fprime-gds's own pytest plugin (fixture
`fprime_test_api`) at them by filling in the plugin's command-line options.
`--fsw-framing` (declared in the root conftest.py) selects the framing (the default run uses CCSDS; a test runs the
suite again with the legacy fprime framing).
"""
from __future__ import annotations

import time
from pathlib import Path

import pytest

from Ground.session import GdsSession


@pytest.fixture(scope="session")
def gds(request, tmp_path_factory):
    workdir = tmp_path_factory.mktemp("gds")
    # The whole system: the RCE with the GDS link, the HBS behind it, the merged dictionary.
    session = GdsSession("Sim", workdir=workdir, framing=request.config.getoption("--fsw-framing"),
                         launch_app=False)
    session.start()
    session.start_deployment()
    ns = request.config.known_args_namespace
    ns.dictionary = str(session.dictionary)
    ns.zmq_transport = [session.zmq_in, session.zmq_out]
    ns.logs = str(workdir / "api-logs")
    ns.files_storage_directory = str(session.files)
    yield session
    session.stop()


@pytest.fixture(scope="session", autouse=True)
def _gds_before_the_plugin(gds):
    """Autouse, so the GDS is up (and the plugin's options set) before fprime_test_api_session."""
    return gds


def wait_connected(api, timeout=20.0):
    """The deployment connects as a client; the first NO_OP that completes proves the link."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            api.send_and_assert_command("Rce.cmdDisp.CMD_NO_OP", timeout=2)
            return
        except AssertionError:
            if time.monotonic() > deadline:
                raise


@pytest.fixture
def api(fprime_test_api):
    wait_connected(fprime_test_api)
    fprime_test_api.clear_histories()
    return fprime_test_api


def send_raw(api, packet: bytes) -> None:
    """Sends a packet through the GDS's framing without encoding it, as `fprime-cli send-raw`
    does (the ZMQ transport wants a length prefix)."""
    import struct
    api.pipeline.client_socket.send(struct.pack(">I", len(packet)) + packet)
