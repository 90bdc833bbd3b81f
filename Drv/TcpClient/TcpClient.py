"""Drv.TcpClient: the flight side of the GDS's TCP link, as a client (loopback only).

A reader thread owns the connection and hands received bytes to the scheduler
with `runtime.deliver`, so components only ever run on the scheduler's thread; it
reads again only once they are handled and no queue holds messages waiting for
room, so a burst from the ground is held back by TCP's own flow control instead
of being dropped. Every (re)connection is announced on `ready` before its first
byte, so the deframer forgets a frame the old connection left unfinished. Bytes
sent while the link is down wait in a bounded buffer.
"""
from __future__ import annotations

import ipaddress
import socket
import threading
import time

from Fw.component import component_base

TcpClientComponentBase = component_base("Drv.TcpClient")

SEND_BUFFER_LIMIT = 1 << 20
# Bytes read at once: the reader waits inside each delivery while a `block` queue is full, so
# this bounds what a burst can put in front of the flight side before TCP's flow control holds
# the ground back.
RECV_SIZE = 16384


class TcpClient(TcpClientComponentBase):
    def __init__(self, name: str, base_id: int = 0, queue_depth: int | None = None):
        super().__init__(name, base_id, queue_depth)
        self.address = "127.0.0.1"
        self.port = 0
        self.reconnect_interval_s = 0.2
        self._sock: socket.socket | None = None
        self._sock_lock = threading.Lock()
        self._pending = bytearray()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.bytes_sent = 0
        self.bytes_received = 0
        self.connected = threading.Event()

    def configure(self, address: str = "127.0.0.1", port: int = 0,
                  reconnect_interval_s: float | None = None) -> None:
        """The server to connect to; reconnect_interval_s overrides the parameter (tests)."""
        if not ipaddress.ip_address(address).is_loopback:
            raise ValueError(f"TcpClient: {address} is not a loopback address")
        self.address, self.port = address, int(port)
        if reconnect_interval_s is not None:
            self.reconnect_interval_s = reconnect_interval_s
            self._interval_fixed = True

    def parametersLoaded(self) -> None:
        self.parameterUpdated(self.base_id)   # take the loaded value as a SET one

    def parameterUpdated(self, id: int) -> None:
        # Read from the reader thread between attempts: a float assignment is atomic.
        value, _ = self.paramGet_RECONNECT_INTERVAL_MS()
        if not getattr(self, "_interval_fixed", False):
            self.reconnect_interval_s = value / 1000.0
        if self.runtime is not None:
            self.log_ACTIVITY_LO_ReconnectIntervalSet(value)

    # ------------------------------------------------------------- lifecycle
    def start(self, runtime) -> None:
        super().start(runtime)
        if not self.port:
            return  # not configured: a deployment without a ground link
        runtime.enable_external_input()
        self._thread = threading.Thread(target=self._reader, name=f"{self.name}-reader", daemon=True)
        self._thread.start()

    def shutdown(self) -> None:
        self._stop.set()
        with self._sock_lock:
            if self._sock is not None:
                try:
                    self._sock.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass
        if self._thread is not None:
            self._thread.join(timeout=2)

    def _reader(self) -> None:
        while not self._stop.is_set():
            try:
                sock = socket.create_connection((self.address, self.port), timeout=2)
            except OSError as error:
                self.runtime.post(self.log_WARNING_LO_ConnectionFailed, self.address, self.port,
                                  str(error)[:128])
                time.sleep(self.reconnect_interval_s)
                continue
            sock.settimeout(None)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            with self._sock_lock:
                self._sock = sock
            self.connected.set()
            self.runtime.post(self._on_connect)
            reason = "closed by the server"
            try:
                while not self._stop.is_set():
                    data = sock.recv(RECV_SIZE)
                    if not data:
                        break
                    if not self.runtime.deliver(self._deliver, data, stop=self._stop):
                        break
            except OSError as error:
                reason = str(error)
            self.connected.clear()
            with self._sock_lock:
                self._sock = None
            sock.close()
            if not self._stop.is_set():
                self.runtime.post(self.log_WARNING_HI_Disconnected, reason[:128])
                time.sleep(self.reconnect_interval_s)

    # ---------------------------------------------------- on the scheduler thread
    def _on_connect(self) -> None:
        self.log_ACTIVITY_HI_Connected(self.address, self.port)
        # Posted after every byte of the previous connection and before any of this one.
        if self.isConnected_ready_OutputPort(0):
            self.ready_out(0)
        if self._pending:
            data, self._pending = bytes(self._pending), bytearray()
            self._write(data)

    def _deliver(self, data: bytes) -> None:
        self.bytes_received += len(data)
        self.tlmWrite_BytesReceived(self.bytes_received)
        self.recv_out(0, data)

    def send_handler(self, portNum: int, data: bytes) -> None:
        self._write(bytes(data))

    def _write(self, data: bytes) -> None:
        with self._sock_lock:
            sock = self._sock
        if sock is None:
            self._pending += data
            overflow = len(self._pending) - SEND_BUFFER_LIMIT
            if overflow > 0:
                # Keep the newest bytes: the oldest telemetry matters least to a ground that reconnects.
                del self._pending[:overflow]
                self.log_WARNING_LO_SendBufferOverflow(overflow)
            return
        try:
            sock.sendall(data)
        except OSError:
            self._pending += data  # the reader notices the broken link and reconnects
            return
        self.bytes_sent += len(data)
        self.tlmWrite_BytesSent(self.bytes_sent)
