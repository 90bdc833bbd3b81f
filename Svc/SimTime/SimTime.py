"""Svc.SimTime: the scheduler's clock as the deployment's time source."""
from __future__ import annotations

from Fw.component import component_base
from Fw.time import Time

SimTimeComponentBase = component_base("Svc.SimTime")


class SimTime(SimTimeComponentBase):
    """Answers time requests with the runtime's clock (`Runtime.now_time()`): virtual time
    from the runtime's epoch, in its time base (workstation time by default). Every component
    of a deployment reads the same clock, so event and telemetry time tags are consistent and
    repeatable from run to run."""

    def __init__(self, name: str, base_id: int = 0, queue_depth: int | None = None):
        super().__init__(name, base_id, queue_depth)

    def timeGetPort_handler(self, portNum: int, *_refs) -> Time:
        if self.runtime is None:
            # Before the deployment starts there is no clock: F Prime's "no time" tag.
            return Time()
        return self.runtime.now_time()
