"""Tester-based unit tests of Svc.ActiveRateGroup."""
import pytest

from Fw.packets import constant
from Fw.runtime import seconds
from Fw.tester import tester_for
from Svc.ActiveRateGroup.ActiveRateGroup import OVERRUN_THROTTLE, ActiveRateGroup
from Svc.RateGroupDriver.RateGroupDriver import RateGroupDriver

PORTS = int(constant("ActiveRateGroupOutputPorts"))


def make(contexts=(10, 11, 12), depth=5):
    component = ActiveRateGroup("rateGroup1", 0x700, depth)
    component.configure(contexts=list(contexts))
    return tester_for(component)


def member_calls(t):
    return t.from_port.get("RateGroupMemberOut", [])


def test_members_called_in_order_with_contexts():
    t = make()
    t.invoke_to_CycleIn(0, 99)
    t.assert_from_RateGroupMemberOut_size(0)  # queued until the thread runs
    t.dispatchAll()
    assert member_calls(t)[:3] == [(0, 10), (1, 11), (2, 12)]
    # Unconfigured ports get context 0; every connected port is called.
    assert [n for n, _ in member_calls(t)] == list(range(PORTS))
    assert member_calls(t)[3] == (3, 0)
    t.assert_events_size(0)
    t.assert_tlm_RgMaxTime(0, 0)


def test_unconnected_members_are_skipped():
    component = ActiveRateGroup("rateGroup1", 0x700, 5)
    component.configure(contexts=[1, 2])
    seen = []
    component.set_output("RateGroupMemberOut", 1, lambda context: seen.append(context))
    component.CycleIn_handlerBase(0, 0)
    component.dispatch_all()
    assert seen == [2]


def test_started_event_in_preamble():
    t = make()
    t.component.preamble()
    t.assert_events_RateGroupStarted_size(1)


def test_cycle_slip_when_a_cycle_arrives_while_one_is_queued():
    t = make()
    t.invoke_to_CycleIn(0, 0)
    t.invoke_to_CycleIn(0, 0)
    t.dispatchOne()
    t.assert_events_RateGroupCycleSlip(0, 0)
    t.assert_tlm_RgCycleSlips(0, 1)
    t.dispatchOne()  # the late cycle itself runs normally
    t.assert_events_RateGroupCycleSlip_size(1)
    t.assert_tlm_RgCycleSlips_size(1)
    assert t.component.cycles == 2


def test_no_slip_when_each_cycle_runs_before_the_next():
    t = make()
    for _ in range(5):
        t.invoke_to_CycleIn(0, 0)
        t.dispatchAll()
    t.assert_events_size(0)
    t.assert_tlm_RgCycleSlips_size(0)


def test_slip_events_are_throttled_and_reopen():
    t = make()
    t.invoke_to_CycleIn(0, 0)
    for _ in range(OVERRUN_THROTTLE + 3):
        t.invoke_to_CycleIn(0, 0)  # always one cycle behind: every cycle slips
        t.dispatchOne()
    t.assert_events_RateGroupCycleSlip_size(OVERRUN_THROTTLE)
    cycles = [e.args[0] for e in t.events_named("RateGroupCycleSlip")]
    assert cycles == list(range(OVERRUN_THROTTLE))
    assert t.tlm_named("RgCycleSlips")[-1].value == OVERRUN_THROTTLE + 3
    t.dispatchOne()  # a good cycle reopens the throttle by one
    t.invoke_to_CycleIn(0, 0)
    t.invoke_to_CycleIn(0, 0)
    t.dispatchOne()
    t.assert_events_RateGroupCycleSlip_size(OVERRUN_THROTTLE + 1)


def test_full_queue_drops_cycles_and_counts_them_as_slips():
    t = make(depth=2)
    for _ in range(4):
        t.invoke_to_CycleIn(0, 0)
    assert t.dispatchAll() == 2
    assert t.component.cycle_slips == 3
    t.assert_tlm_RgCycleSlips(0, 3)


def test_max_time_measures_queueing_in_virtual_time():
    t = make()
    t.invoke_to_CycleIn(0, 0)
    t.runtime.run_for(1500)
    t.dispatchAll()
    t.invoke_to_CycleIn(0, 0)
    t.runtime.run_for(500)
    t.dispatchAll()
    assert [r.value for r in t.tlm_named("RgMaxTime")] == [1500]  # on change: max unchanged


def test_driven_by_driver_in_virtual_time_without_slips():
    t = make(contexts=[7])
    driver = RateGroupDriver("rateGroupDriver")
    driver.configure(dividers=[2], rate_hz=10)
    driver.set_output("CycleOut", 0, t.component.input_entry("CycleIn", 0))
    t.component.start(t.runtime)
    driver.start(t.runtime)
    t.runtime.run_for(seconds(1) + 1)
    assert [c for n, c in member_calls(t) if n == 0] == [7] * 5
    assert t.component.cycle_slips == 0
    assert t.component.max_time == 0


@pytest.mark.parametrize("contexts", [[0] * (PORTS + 1), [-1], [2 ** 32], ["a"]])
def test_configure_rejects_bad_contexts(contexts):
    with pytest.raises(ValueError):
        ActiveRateGroup("rateGroup1").configure(contexts=contexts)
