"""Test harness: two SimUart instances under Testers on one runtime, a pushing sender and a
checker that holds every delivered chunk against the bytes that were sent."""
from __future__ import annotations

import random

from Fw.runtime import Runtime
from Fw.tester import tester_for

from Drv.SimUart.link import SerialLink
from Drv.SimUart.SimUart import SEND_OK, SimUart
from Drv.SimUart.wire import OFFSET_MODULUS


def pair(rate=10_000, *, seed=0, carrier_detect=True, faults=None, **configure):
    """(runtime, link, tester of 'rce', tester of 'hbs'), attached and configured alike."""
    runtime = Runtime()
    rce = tester_for(SimUart("rce", 0x4000), runtime)
    hbs = tester_for(SimUart("hbs", 0x4100), runtime)
    for t in (rce, hbs):
        t.use_runtime_time = True  # event times (and throttling) follow the virtual clock
        if configure:
            assert t.component.configure(**configure)
    link = SerialLink(runtime, rate, seed=seed, carrier_detect=carrier_detect, faults=faults)
    link.attach(rce.component, hbs.component)
    return runtime, link, rce, hbs


def payload(size: int, seed: int = 1) -> bytes:
    return random.Random(seed).randbytes(size)


class Pusher:
    """A sender faster than the link: writes `write_size` pieces until SEND_RETRY, resumes
    only when `ready` arrives (never polls), and counts what it did."""

    def __init__(self, tester, data: bytes, write_size: int = 1000):
        self.tester = tester
        self.data = data
        self.write_size = write_size
        self.position = 0
        self.statuses: list[str] = []
        self.readies = 0
        tester.from_ready_handler = self._ready

    def _ready(self, _num):
        self.readies += 1
        self.push()

    def push(self) -> None:
        while self.position < len(self.data):
            piece = self.data[self.position:self.position + self.write_size]
            status = self.tester.invoke_to_send(0, piece)
            self.statuses.append(status)
            if status != SEND_OK:
                return
            self.position += len(piece)

    @property
    def done(self) -> bool:
        return self.position == len(self.data)


class StreamChecker:
    """Follows the receiver's `recv` and `lost` calls in the order they happen.

    Every delivered chunk must equal the sent bytes at the current stream position; every
    `lost` report must start exactly there. Corrupted or misplaced data fails at once.
    """

    def __init__(self, tester, runtime, sent: bytes):
        self.sent = sent
        self.runtime = runtime
        self.position = 0
        self.delivered = 0
        self.lost = 0
        self.chunks: list[tuple[int, int, int]] = []  # (time_us, position, size)
        self.losses: list[tuple[int, int]] = []
        tester.from_recv_handler = self._recv
        tester.from_lost_handler = self._lost

    def _recv(self, _num, data):
        data = bytes(data)
        expected = self.sent[self.position:self.position + len(data)]
        assert data == expected, \
            f"corrupted or misplaced chunk of {len(data)} bytes at stream position {self.position}"
        self.chunks.append((self.runtime.now_us, self.position, len(data)))
        self.position += len(data)
        self.delivered += len(data)

    def _lost(self, _num, offset, size):
        assert offset == self.position % OFFSET_MODULUS, \
            f"loss reported at offset {offset}, stream is at {self.position}"
        self.losses.append((offset, size))
        self.position += size
        self.lost += size

    @property
    def last_arrival_us(self) -> int:
        return self.chunks[-1][0]
