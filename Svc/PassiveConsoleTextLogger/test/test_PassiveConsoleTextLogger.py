"""Tester-based unit tests of Svc.PassiveConsoleTextLogger."""
import logging

import pytest

from Fw.tester import tester_for
from Fw.time import Time
from Svc.PassiveConsoleTextLogger.PassiveConsoleTextLogger import PassiveConsoleTextLogger
from Svc.TlmChan.TlmChan import TlmChan


@pytest.fixture
def t():
    return tester_for(PassiveConsoleTextLogger("textLogger"))


@pytest.mark.parametrize("severity, level", [
    ("FATAL", logging.CRITICAL), ("WARNING_HI", logging.ERROR), ("WARNING_LO", logging.WARNING),
    ("COMMAND", logging.INFO), ("ACTIVITY_HI", logging.INFO), ("ACTIVITY_LO", logging.INFO),
    ("DIAGNOSTIC", logging.DEBUG)])
def test_text_event_is_logged_at_its_level(t, caplog, severity, level):
    with caplog.at_level(logging.DEBUG, logger="fsw.events.textLogger"):
        t.invoke_to_TextLogger(0, 0x123, Time(7, 42, 2, 0), severity, "Hello 5")
    (rec,) = caplog.records
    assert rec.name == "fsw.events.textLogger"
    assert rec.levelno == level
    assert rec.getMessage() == f"EVENT: (291) (2:7,42) {severity}: Hello 5"


def test_configured_logger_name(t, caplog):
    t.component.configure(logger="console")
    with caplog.at_level(logging.INFO, logger="console"):
        t.invoke_to_TextLogger(0, 1, Time(), "ACTIVITY_HI", "x")
    assert [r.name for r in caplog.records] == ["console"]


def test_component_text_events_reach_the_console(caplog):
    # Wired as a topology does: a component's text event port -> TextLogger.
    logger = PassiveConsoleTextLogger("textLogger")
    source = TlmChan("tlmSend")
    source.set_output("LogText", 0, logger.input_entry("TextLogger", 0))
    source.configure(max_channels=1)
    source.TlmRecv_handlerBase(0, 1, Time(), b"\x00")
    with caplog.at_level(logging.INFO, logger="fsw.events.textLogger"):
        source.TlmRecv_handlerBase(0, 2, Time(), b"\x00")
    (rec,) = caplog.records
    assert rec.levelno == logging.ERROR
    assert rec.getMessage().endswith(
        "WARNING_HI: Channel 0x2 discarded: telemetry table full (1 channels)")
