"""Drv.SimUart under Testers: two instances joined by a SerialLink, in virtual time."""

import pytest

from Fw.component import BUSY, UNTIL_INPUT
from Fw.model import component_symbol, project_model
from Fw.runtime import Runtime
from Fw.tester import tester_for
from Fw.topology import implementation_class

from Drv.SimUart.link import LinkFaults, SerialLink
from Drv.SimUart.SimUart import SEND_ERROR, SEND_OK, SEND_RETRY, SimUart
from Drv.SimUart.test.harness import Pusher, StreamChecker, pair, payload
from Drv.SimUart.wire import OVERHEAD, wire_size

MIB = 1 << 20


def last(tester, channel):
    tester.invoke_to_run(0, 0)   # the counters go down from the rate group's call
    return tester.tlm_named(channel)[-1].value


# --------------------------------------------------------------------- timing
@pytest.mark.parametrize("rate", [10_000, 40_000])
def test_one_mebibyte_takes_the_modelled_time(rate):
    runtime, link, rce, hbs = pair(rate)
    data = payload(MIB)
    pusher = Pusher(rce, data)
    checker = StreamChecker(hbs, runtime, data)
    pusher.push()
    runtime.run_for(200_000_000)
    assert pusher.done and checker.delivered == MIB and checker.lost == 0
    # The sender keeps the line saturated, so the last byte lands exactly when the wire has
    # carried every payload byte plus 16 bytes of framing per 512-byte frame.
    wire = wire_size(MIB, 512)
    assert wire == MIB + 2048 * OVERHEAD == 1_081_344
    assert checker.last_arrival_us == wire * 1_000_000 // rate
    assert checker.last_arrival_us == {10_000: 108_134_400, 40_000: 27_033_600}[rate]
    assert MIB * 1_000_000 // rate < checker.last_arrival_us < 1.04 * MIB * 1_000_000 / rate
    assert last(rce, "FramesSent") == 2048
    rce.assert_tlm_BytesSent(len(rce.tlm_named("BytesSent")) - 1, MIB)
    assert last(hbs, "BytesReceived") == MIB and last(hbs, "FramesReceived") == 2048
    assert {t.value for t in hbs.tlm_named("FramesCorrupted")} == {0}
    assert {t.value for t in hbs.tlm_named("BytesLost")} == {0}
    assert {t.value for t in hbs.tlm_named("BytesDropped")} == {0}
    assert hbs.events == []


def test_a_byte_arrives_one_frame_time_after_it_is_written():
    runtime, link, rce, hbs = pair()
    checker = StreamChecker(hbs, runtime, b"AB")
    runtime.run_for(1_000)
    assert rce.invoke_to_send(0, b"A") == SEND_OK            # 17 characters: 1.7 ms
    assert rce.invoke_to_send(0, b"B") == SEND_OK            # waits for the line
    runtime.run_for(1_000_000)
    assert [(t, size) for t, _, size in checker.chunks] == [(2_700, 1), (4_400, 1)]


def test_counters_go_down_from_run_once_per_change():
    runtime, link, rce, hbs = pair()
    checker = StreamChecker(hbs, runtime, b"AB")
    assert rce.component.idle_until("run") == UNTIL_INPUT   # nothing to report yet
    assert rce.invoke_to_send(0, b"AB") == SEND_OK
    runtime.run_for(1_000_000)
    assert checker.delivered == 2
    # Frames crossed, yet no channel was written per frame: run writes them.
    assert rce.tlm_named("BytesSent") == [] and hbs.tlm_named("BytesReceived") == []
    assert rce.component.idle_until("run") == hbs.component.idle_until("run") == BUSY
    assert last(rce, "BytesSent") == 2 and last(hbs, "BytesReceived") == 2
    assert rce.component.idle_until("run") == hbs.component.idle_until("run") == UNTIL_INPUT
    rce.invoke_to_run(0, 0)
    rce.assert_tlm_BytesSent_size(1)   # unchanged: nothing written again


def test_full_duplex_both_directions_at_full_rate():
    runtime, link, rce, hbs = pair()
    up, down = payload(64 * 1024, seed=2), payload(64 * 1024, seed=3)
    senders = [Pusher(rce, up), Pusher(hbs, down)]
    at_hbs, at_rce = StreamChecker(hbs, runtime, up), StreamChecker(rce, runtime, down)
    for s in senders:
        s.push()
    runtime.run_for(30_000_000)
    expected = wire_size(64 * 1024, 512) * 100
    assert at_hbs.delivered == at_rce.delivered == 64 * 1024
    assert at_hbs.last_arrival_us == at_rce.last_arrival_us == expected


# ------------------------------------------------------------- back-pressure
def test_fast_sender_with_small_buffer_loses_nothing():
    runtime, link, rce, hbs = pair(tx_buffer_size=600)
    data = payload(100_000, seed=4)
    pusher = Pusher(rce, data, write_size=500)
    checker = StreamChecker(hbs, runtime, data)
    pusher.push()
    runtime.run_for(20_000_000)
    assert pusher.done and checker.delivered == len(data) and checker.lost == 0
    retries = pusher.statuses.count(SEND_RETRY)
    assert retries > 100 and pusher.readies == retries       # every RETRY answered by a ready
    assert set(pusher.statuses) == {SEND_OK, SEND_RETRY}
    assert last(rce, "SendRetries") == retries
    assert last(rce, "TxBufferHighWater") <= 600
    assert rce.component.bytes_sent == len(data)


def test_retry_takes_nothing_and_ready_comes_when_the_write_fits():
    runtime, link, rce, hbs = pair(tx_buffer_size=1000)
    assert rce.invoke_to_send(0, payload(800)) == SEND_OK    # 512 on the line, 288 waiting
    assert rce.component.tx_buffered == 288
    assert rce.invoke_to_send(0, payload(800, seed=9)) == SEND_RETRY
    assert rce.component.tx_buffered == 288                  # all or nothing
    rce.assert_from_ready_size(0)
    runtime.run_for(528 * 100)          # run_for stops before the events of its end instant
    rce.assert_from_ready_size(0)
    runtime.run_for(1)
    # The first frame left the line; the 288 waiting bytes went on it: 1000 bytes free.
    rce.assert_from_ready_size(1)
    assert rce.invoke_to_send(0, payload(800, seed=9)) == SEND_OK
    runtime.run_for(1_000_000)
    rce.assert_from_ready_size(1)                            # no RETRY since, no ready
    assert b"".join(bytes(d) for _, d in hbs.from_port["recv"]) == \
        payload(800) + payload(800, seed=9)


def test_refused_writes_report_the_reason():
    runtime, link, rce, hbs = pair(tx_buffer_size=100)
    assert rce.invoke_to_send(0, b"") == SEND_OK
    assert rce.invoke_to_send(0, bytes(101)) == SEND_ERROR
    rce.assert_events_SendRejected(0, 101, "larger than the 100-byte transmit buffer")
    assert rce.invoke_to_send(0, 5) == SEND_ERROR
    rce.assert_events_SendRejected(1, 0, "not a byte buffer: int")
    alone = tester_for(SimUart("alone", 0x300))
    assert alone.invoke_to_send(0, b"x") == SEND_ERROR
    alone.assert_events_SendRejected(0, 1, "not attached to a serial link")
    runtime.run_for(1_000_000)
    assert "recv" not in hbs.from_port and rce.component.frames_sent == 0


def test_configure_refuses_bad_values_with_an_event():
    uart = SimUart("u", 0x500)
    t = tester_for(uart)
    assert uart.configure(tx_buffer_size=2048, max_frame_payload=256)
    assert (uart.tx_buffer_size, uart.max_frame_payload) == (2048, 256)
    assert not uart.configure(max_frame_payload=4096, tx_buffer_size=0, baud=9600,
                              **{"max_frame_payload_": 1})
    assert not uart.configure(tx_buffer_size="big")
    assert not uart.configure(max_frame_payload=True)
    assert (uart.tx_buffer_size, uart.max_frame_payload) == (2048, 256)
    reasons = [e.args[0] for e in t.events_named("ConfigurationRejected")]
    assert reasons == ["max_frame_payload 4096 is outside 1..4095",
                       "tx_buffer_size 0 is outside 1..4294967295",
                       "unknown setting 'baud'",
                       "unknown setting 'max_frame_payload_'",
                       "tx_buffer_size must be an integer, got 'big'",
                       "max_frame_payload must be an integer, got True"]


def test_buffer_cannot_shrink_below_what_it_holds():
    runtime, link, rce, hbs = pair(tx_buffer_size=2000)
    rce.invoke_to_send(0, bytes(1500))                        # 988 left waiting
    assert not rce.component.configure(tx_buffer_size=500)
    assert rce.component.tx_buffer_size == 2000
    rce.assert_events_ConfigurationRejected(
        0, "tx_buffer_size 500 is below the 988 bytes buffered")


def test_frame_payload_size_is_honoured():
    runtime, link, rce, hbs = pair(max_frame_payload=100)
    checker = StreamChecker(hbs, runtime, payload(1000))
    Pusher(rce, payload(1000)).push()
    runtime.run_for(10_000_000)
    assert [c[2] for c in checker.chunks] == [100] * 10
    assert checker.last_arrival_us == 10 * (100 + OVERHEAD) * 100


# ------------------------------------------------------------------ faults
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_bit_errors_never_deliver_corrupted_data_and_every_loss_is_reported(seed):
    runtime, link, rce, hbs = pair(seed=seed, faults=LinkFaults(bit_error_rate=2e-5))
    data = payload(256 * 1024, seed=seed)
    pusher = Pusher(rce, data)
    checker = StreamChecker(hbs, runtime, data)              # fails on any bad chunk
    pusher.push()
    runtime.run_for(60_000_000)
    assert link.stats(rce.component).bits_flipped > 10       # the faults really happened
    tail = len(data) - checker.position                      # a lost last frame has no successor
    assert 0 <= tail <= 512
    assert checker.lost > 0 and checker.delivered + checker.lost + tail == len(data)
    uart = hbs.component
    assert uart.bytes_lost == checker.lost == last(hbs, "BytesLost")
    lost_frames = (checker.lost + tail) // 512
    # Every damaged frame is thrown away whole, and nothing else is.
    assert uart.bytes_dropped == last(hbs, "BytesDropped") == \
        checker.lost + tail + lost_frames * OVERHEAD
    assert 1 <= last(hbs, "FramesCorrupted") <= lost_frames
    assert last(hbs, "FramesReceived") + lost_frames == 512
    # Reported as events (throttled: at most 10 of a kind per minute of virtual time).
    assert 1 <= len(hbs.events_named("DataLost")) <= 10
    assert 1 <= len(hbs.events_named("FrameDropped")) <= 10
    first = hbs.events_named("DataLost")[0]
    assert first.args == [checker.losses[0][0], checker.losses[0][1]]


def test_dropped_bytes_are_detected_not_delivered():
    runtime, link, rce, hbs = pair(seed=5, faults=LinkFaults(drop_rate=1e-4))
    data = payload(128 * 1024, seed=5)
    checker = StreamChecker(hbs, runtime, data)
    Pusher(rce, data).push()
    runtime.run_for(60_000_000)
    assert link.stats(rce.component).bytes_dropped > 3
    assert checker.lost > 0 and hbs.events_named("DataLost")


def test_throttled_events_resume_after_a_minute_but_counters_count_all():
    runtime, link, rce, hbs = pair(seed=6, faults=LinkFaults(bit_error_rate=1e-4))
    first, second = payload(300 * 1024, seed=6), payload(100 * 1024, seed=7)
    checker = StreamChecker(hbs, runtime, first + second)
    pusher = Pusher(rce, first)
    pusher.push()
    runtime.run_for(40_000_000)                              # ~32 s of line time
    assert pusher.done
    corrupted = last(hbs, "FramesCorrupted")
    assert corrupted > 10 and len(hbs.events_named("FrameDropped")) == 10
    runtime.run_for(60_000_000)                              # idle past the minute
    Pusher(rce, second).push()
    runtime.run_for(30_000_000)
    assert len(hbs.events_named("FrameDropped")) > 10
    assert last(hbs, "FramesCorrupted") > corrupted


def test_cut_link_loses_bytes_reports_carrier_and_the_gap():
    runtime, link, rce, hbs = pair()
    data = payload(40_000, seed=8)
    checker = StreamChecker(hbs, runtime, data)
    pusher = Pusher(rce, data)
    pusher.push()
    runtime.after(1_000_000, link.cut)
    runtime.after(2_000_000, link.restore)
    runtime.run_for(10_000_000)
    assert pusher.done                                       # the sender was never blocked
    for t in (rce, hbs):
        assert [e.name for e in t.events if e.name.startswith("Link")] == \
            ["LinkCut", "LinkRestored"]
    # 1 s of line time is lost: about 10,000 characters, i.e. whole frames plus the two
    # frames the cut and restore split.
    assert len(checker.losses) == 1
    offset, size = checker.losses[0]
    assert 9_000 <= size <= 11_000 and size % 512 == 0
    hbs.assert_events_DataLost(0, offset, size)
    assert checker.delivered + size == len(data)
    assert link.stats(rce.component).bytes_cut >= 10_000 - 1


def test_silent_cut_without_carrier_detect_still_shows_as_a_gap():
    runtime, link, rce, hbs = pair(carrier_detect=False)
    data = payload(20_000, seed=9)
    checker = StreamChecker(hbs, runtime, data)
    Pusher(rce, data).push()
    runtime.after(500_000, link.cut)
    runtime.after(700_000, link.restore)
    runtime.run_for(10_000_000)
    assert not rce.events_named("LinkCut") and not hbs.events_named("LinkCut")
    assert checker.lost > 0 and checker.delivered + checker.lost == len(data)
    hbs.assert_events_DataLost_size(1)


def test_restarted_peer_is_not_a_loss():
    runtime, link, rce, hbs = pair()
    hbs.invoke_to_send(0, b"before reboot")
    runtime.run_for(1_000_000)
    fresh = tester_for(SimUart("hbs", 0x4100), runtime)
    fresh.use_runtime_time = True
    link.attach(rce.component, fresh.component)              # the rebooted HBS's UART
    fresh.invoke_to_send(0, b"after")
    runtime.run_for(1_000_000)
    assert [bytes(d) for _, d in rce.from_port["recv"]] == [b"before reboot", b"after"]
    rce.assert_events_PeerStarted(0, 0)
    rce.assert_events_DataLost_size(0)


# ------------------------------------------------------------ framework fit
def test_topology_builder_finds_and_builds_it():
    model = project_model()
    cls = implementation_class(model, component_symbol(model, "Drv.SimUart"))
    assert cls is SimUart
    uart = cls("uart", 0x1000, None)
    assert uart.SPEC.kind == "passive" and uart.queue is None


def test_unconnected_outputs_are_optional():
    # In a deployment only recv and send may be wired; ready, lost, events and telemetry
    # left open must not break anything.
    runtime = Runtime()
    a, b = SimUart("a"), SimUart("b")
    got = []
    b.set_output("recv", 0, lambda data: got.append(bytes(data)))
    link = SerialLink(runtime, faults=LinkFaults(drop_rate=0.001), seed=1)
    link.attach(a, b)
    accepted = bytearray()
    for i in range(40):
        piece = payload(300, seed=i)
        if a.send_handler(0, piece) == SEND_OK:
            accepted += piece
        runtime.run_for(20_000)
    runtime.run_for(10_000_000)
    assert len(got) > 5 and b.bytes_lost > 0
    position = 0
    for chunk in got:                                       # in order, each intact
        found = accepted.find(chunk, position)
        assert found >= position
        position = found + len(chunk)
    assert sum(map(len, got)) + b.bytes_lost + (len(accepted) - position) == len(accepted)
