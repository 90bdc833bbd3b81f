"""Unit tests of Drv.TcpClient against a loopback server."""
import socket
import time

import pytest

from Fw.runtime import Runtime
from Fw.tester import tester_for
from Drv.TcpClient.TcpClient import TcpClient


def run_until(runtime, predicate, wall_timeout=5.0):
    deadline = time.monotonic() + wall_timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        runtime.run_for(2_000)
        time.sleep(0.001)
    return True


@pytest.fixture
def server():
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    s.bind(("127.0.0.1", 0))
    s.listen(1)
    yield s
    s.close()


def test_buffers_until_connected_then_exchanges_bytes(server):
    client = TcpClient("comDriver", 0xC00)
    t = tester_for(client)
    t.use_runtime_time = True
    client.configure("127.0.0.1", server.getsockname()[1])
    t.invoke_to_send(0, b"early bytes ")   # before the link is up: held, not lost
    client.start(t.runtime)
    conn, _ = server.accept()
    try:
        assert run_until(t.runtime, lambda: client.connected.is_set() and t.events_named("Connected"))
        t.invoke_to_send(0, b"late bytes")
        received = b""
        conn.settimeout(5)
        while len(received) < len(b"early bytes late bytes"):
            received += conn.recv(100)
        assert received == b"early bytes late bytes"
        conn.sendall(b"uplink")
        assert run_until(t.runtime, lambda: t.from_port.get("recv"))
        assert b"".join(c[1] for c in t.from_port["recv"]) == b"uplink"
        t.assert_events_Connected(0, "127.0.0.1", server.getsockname()[1])
    finally:
        conn.close()
        client.shutdown()


def test_reports_disconnect_and_reconnects(server):
    client = TcpClient("comDriver")
    t = tester_for(client)
    client.configure("127.0.0.1", server.getsockname()[1], reconnect_interval_s=0.05)
    client.start(t.runtime)
    conn, _ = server.accept()
    assert run_until(t.runtime, lambda: t.events_named("Connected"))
    conn.close()
    assert run_until(t.runtime, lambda: t.events_named("Disconnected"))
    conn2, _ = server.accept()
    assert run_until(t.runtime, lambda: len(t.events_named("Connected")) == 2)
    conn2.close()
    client.shutdown()


def test_connection_failure_is_an_event():
    port = socket.socket()
    port.bind(("127.0.0.1", 0))
    number = port.getsockname()[1]
    port.close()  # nothing listens there now
    client = TcpClient("comDriver")
    t = tester_for(client)
    client.configure("127.0.0.1", number, reconnect_interval_s=0.05)
    client.start(t.runtime)
    assert run_until(t.runtime, lambda: t.events_named("ConnectionFailed"))
    client.shutdown()


def test_refuses_non_loopback_address():
    with pytest.raises(ValueError, match="loopback"):
        TcpClient("comDriver").configure("10.0.0.1", 50000)


def test_reconnect_interval_parameter():
    client = TcpClient("comDriver", 0xC00)
    t = tester_for(client)
    t.paramSet_RECONNECT_INTERVAL_MS(750)
    client.loadParameters()
    assert client.reconnect_interval_s == 0.75
    t.assert_events_ReconnectIntervalSet(0, 750)
    t.sendCmd_RECONNECT_INTERVAL_MS_PRM_SET(1, 100)
    assert client.reconnect_interval_s == 0.1
    t.assert_cmd_response(0, t.opcode("RECONNECT_INTERVAL_MS_PRM_SET"), 1, "OK")
