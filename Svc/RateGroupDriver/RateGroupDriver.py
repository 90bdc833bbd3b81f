"""Svc.RateGroupDriver: divides the scheduler's base tick into rate-group cycles."""
from __future__ import annotations

import logging
from typing import Iterable

from Fw.component import component_base
from Fw.runtime import US_PER_S, Timer

RateGroupDriverComponentBase = component_base("Svc.RateGroupDriver")

log = logging.getLogger(__name__)


class RateGroupDriver(RateGroupDriverComponentBase):
    """On every base tick, calls `CycleOut[i]` when `tick % divisor[i] == offset[i]`.

    The base tick comes from the runtime (`configure(period_us=...)` or `rate_hz=...`: a
    timer started by `start`) or from `CycleIn` (an external tick source). The context passed
    on is the tick count, which wraps at the product of the divisors so that no divider ever
    skips a cycle at the wrap (F Prime's rollover).
    """

    def __init__(self, name: str, base_id: int = 0, queue_depth: int | None = None):
        super().__init__(name, base_id, queue_depth)
        self.dividers: list[tuple[int, int]] = []
        self.period_us: int | None = None
        self.ticks = 0
        self.rollover = 1
        self._timer: Timer | None = None
        self._warned = False

    def configure(self, *, dividers: Iterable[int | tuple[int, int]],
                  period_us: int | None = None, rate_hz: float | None = None) -> None:
        """`dividers[i]` drives `CycleOut[i]`: a divisor, or (divisor, offset); divisor 0
        disables the port. The base rate: `period_us` or `rate_hz` (omit both when `CycleIn`
        is driven from outside)."""
        table = []
        for entry in dividers:
            divisor, offset = (entry, 0) if isinstance(entry, int) else tuple(entry)
            if divisor < 0 or offset < 0:
                raise ValueError(f"{self.name}: divider {entry!r} is negative")
            if divisor and offset >= divisor:
                # F Prime refuses it too: the port would never be called.
                raise ValueError(f"{self.name}: offset {offset} is not below divisor {divisor}")
            table.append((int(divisor), int(offset)))
        ports = self.getNum_CycleOut_OutputPorts()
        if len(table) > ports:
            raise ValueError(f"{self.name}: {len(table)} dividers for {ports} CycleOut ports")
        if period_us is not None and rate_hz is not None:
            raise ValueError(f"{self.name}: give period_us or rate_hz, not both")
        if rate_hz is not None:
            if rate_hz <= 0:
                raise ValueError(f"{self.name}: rate_hz must be positive")
            period_us = round(US_PER_S / rate_hz)
        if period_us is not None and period_us <= 0:
            raise ValueError(f"{self.name}: period_us must be positive")
        self.dividers = table
        self.period_us = period_us
        self.rollover = 1
        for divisor, _ in table:
            if divisor:
                self.rollover *= divisor
        self.ticks = 0

    def start(self, runtime) -> None:
        super().start(runtime)
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None
        if self.period_us is not None:
            self._timer = runtime.every(self.period_us, self._tick)

    def shutdown(self) -> None:
        """Stops the base tick (the topology calls it on stop)."""
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None

    def CycleIn_handler(self, portNum: int, context: int) -> None:
        self._tick()

    def _tick(self) -> None:
        if not self.dividers and not self._warned:
            # F Prime asserts here; a silent driver would be harder to diagnose than a warning.
            log.warning("%s: ticked before configure(dividers=...): no rate group runs", self.name)
            self._warned = True
        context = self.ticks & 0xFFFFFFFF
        for port, (divisor, offset) in enumerate(self.dividers):
            if divisor and self.ticks % divisor == offset \
                    and self.isConnected_CycleOut_OutputPort(port):
                self.CycleOut_out(port, context)
        self.ticks = (self.ticks + 1) % self.rollover
