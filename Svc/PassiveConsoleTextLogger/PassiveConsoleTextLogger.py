"""Svc.PassiveConsoleTextLogger: text events to Python logging (the live deployment's console)."""
from __future__ import annotations

import logging

from Fw.component import component_base
from Fw.time import Time

PassiveConsoleTextLoggerComponentBase = component_base("Svc.PassiveConsoleTextLogger")

# Event severities as logging levels, so the usual logging configuration (handlers, level
# thresholds) decides what reaches the console.
LEVELS = {
    "FATAL": logging.CRITICAL, "WARNING_HI": logging.ERROR, "WARNING_LO": logging.WARNING,
    "COMMAND": logging.INFO, "ACTIVITY_HI": logging.INFO, "ACTIVITY_LO": logging.INFO,
    "DIAGNOSTIC": logging.DEBUG,
}


class PassiveConsoleTextLogger(PassiveConsoleTextLoggerComponentBase):
    """Logs each text event as F Prime's console logger prints it:
    `EVENT: (<id>) (<base>:<seconds>,<useconds>) <SEVERITY>: <text>`."""

    def __init__(self, name: str, base_id: int = 0, queue_depth: int | None = None):
        super().__init__(name, base_id, queue_depth)
        self.logger = logging.getLogger(f"fsw.events.{name}")

    def configure(self, *, logger: str | None = None) -> None:
        """Logs to the named logger instead of `fsw.events.<instance name>`."""
        if logger is not None:
            self.logger = logging.getLogger(logger)

    def TextLogger_handler(self, portNum: int, id: int, timeTag: Time, severity: str,
                           text: str) -> None:
        level = LEVELS.get(severity, logging.WARNING)
        self.logger.log(level, "EVENT: (%d) (%d:%d,%d) %s: %s", id, timeTag.base,
                        timeTag.seconds, timeTag.useconds, severity, text)
