"""Tester-based unit tests of Svc.SimTime."""
from Fw.runtime import DEFAULT_EPOCH_S, Runtime, seconds
from Fw.tester import tester_for
from Fw.time import TB_NONE, TB_PROC_TIME, TB_WORKSTATION_TIME, Time
from Svc.SimTime.SimTime import SimTime


def test_time_follows_the_scheduler_clock():
    t = tester_for(SimTime("simTime"))
    assert t.invoke_to_timeGetPort(0) == Time(DEFAULT_EPOCH_S, 0, TB_WORKSTATION_TIME, 0)
    t.runtime.run_for(seconds(12.345678))
    assert t.invoke_to_timeGetPort(0) == Time(DEFAULT_EPOCH_S + 12, 345678, TB_WORKSTATION_TIME, 0)


def test_time_base_and_epoch_come_from_the_runtime():
    runtime = Runtime(epoch_s=1000, time_base=TB_PROC_TIME)
    t = tester_for(SimTime("simTime"), runtime)
    runtime.run_for(1_500_000)
    assert t.invoke_to_timeGetPort(0) == Time(1001, 500_000, TB_PROC_TIME, 0)


def test_time_is_monotonic_across_timers():
    t = tester_for(SimTime("simTime"))
    seen = []
    t.runtime.every(250_000, lambda: seen.append(t.invoke_to_timeGetPort(0)))
    t.runtime.run_for(seconds(1) + 1)
    epoch_us = DEFAULT_EPOCH_S * 1_000_000
    assert [s.microseconds - epoch_us for s in seen] == [250_000, 500_000, 750_000, 1_000_000]


def test_no_runtime_gives_no_time():
    component = SimTime("simTime")
    assert component.timeGetPort_handlerBase(0) == Time(0, 0, TB_NONE, 0)


def test_a_component_time_tags_use_the_clock():
    # Wired as a deployment does: another component's time get port -> timeGetPort.
    from Svc.TlmChan.TlmChan import TlmChan
    runtime = Runtime(epoch_s=50)
    clock = SimTime("simTime")
    clock.start(runtime)
    user = TlmChan("tlmSend")
    user.set_output("Time", 0, clock.input_entry("timeGetPort", 0))
    runtime.run_for(seconds(2))
    assert user.getTime() == Time(52, 0, TB_WORKSTATION_TIME, 0)
