"""Tester-based unit tests of Svc.RateGroupDriver."""
import logging

import pytest

from Fw.runtime import seconds
from Fw.tester import tester_for
from Svc.RateGroupDriver.RateGroupDriver import RateGroupDriver


def make(**kw):
    component = RateGroupDriver("rateGroupDriver")
    component.configure(**kw)
    return tester_for(component)


def calls(t):
    return [(num, context) for num, context in t.from_port.get("CycleOut", [])]


def test_dividers_select_ticks():
    t = make(dividers=[1, 2, 4])
    for _ in range(8):
        t.invoke_to_CycleIn(0, 0)
    got = calls(t)
    assert [c for n, c in got if n == 0] == list(range(8))
    assert [c for n, c in got if n == 1] == [0, 2, 4, 6]
    assert [c for n, c in got if n == 2] == [0, 4]
    # Within one tick, ports in order.
    assert got[:3] == [(0, 0), (1, 0), (2, 0)]


def test_offsets_spread_rate_groups():
    t = make(dividers=[(4, 0), (4, 1), (4, 3)])
    for _ in range(8):
        t.invoke_to_CycleIn(0, 0)
    assert calls(t) == [(0, 0), (1, 1), (2, 3), (0, 4), (1, 5), (2, 7)]


def test_tick_count_rolls_over_at_product_of_divisors():
    t = make(dividers=[2, 3])
    for _ in range(13):
        t.invoke_to_CycleIn(0, 0)
    assert [c for n, c in calls(t) if n == 0] == [0, 2, 4, 0, 2, 4, 0]
    assert [c for n, c in calls(t) if n == 1] == [0, 3, 0, 3, 0]


def test_zero_divisor_disables_port():
    t = make(dividers=[0, 1])
    for _ in range(3):
        t.invoke_to_CycleIn(0, 0)
    assert {n for n, _ in calls(t)} == {1}


def test_runtime_drives_the_base_rate():
    t = make(dividers=[1, 10], rate_hz=10)
    t.component.start(t.runtime)
    t.runtime.run_for(seconds(2) + 1)
    got = calls(t)
    assert len([1 for n, _ in got if n == 0]) == 20
    assert len([1 for n, _ in got if n == 1]) == 2
    t.component.shutdown()
    t.clearHistory()
    t.runtime.run_for(seconds(1))
    t.assert_from_CycleOut_size(0)


def test_period_us_and_restart_keep_one_timer():
    t = make(dividers=[1], period_us=250_000)
    t.component.start(t.runtime)
    t.component.start(t.runtime)  # a second start must not double the rate
    t.runtime.run_for(seconds(1) + 1)
    t.assert_from_CycleOut_size(4)


def test_unconnected_ports_are_skipped():
    component = RateGroupDriver("rateGroupDriver")
    component.configure(dividers=[1, 1])
    seen = []
    component.set_output("CycleOut", 1, lambda context: seen.append(context))
    component.CycleIn_handlerBase(0, 0)
    assert seen == [0]


def test_unconfigured_driver_warns_once_and_calls_nothing(caplog):
    t = tester_for(RateGroupDriver("rateGroupDriver"))
    with caplog.at_level(logging.WARNING):
        t.invoke_to_CycleIn(0, 0)
        t.invoke_to_CycleIn(0, 0)
    t.assert_from_CycleOut_size(0)
    assert len([r for r in caplog.records if "before configure" in r.message]) == 1


@pytest.mark.parametrize("kw", [
    {"dividers": [(2, 2)]},
    {"dividers": [-1]},
    {"dividers": [1, 1, 1, 1]},
    {"dividers": [1], "rate_hz": 0},
    {"dividers": [1], "period_us": 0},
    {"dividers": [1], "period_us": 10, "rate_hz": 1},
])
def test_configure_rejects_bad_values(kw):
    with pytest.raises(ValueError):
        RateGroupDriver("rateGroupDriver").configure(**kw)
