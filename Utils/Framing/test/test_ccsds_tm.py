"""CCSDS downlink: our TmFramer into the GDS's TM deframers, and our TmDeframer."""

import logging
import random

import pytest
from fprime_gds.common.communication.ccsds.tm_frame_aggregator import (
    TmFrameAggregatorFramerDeframer,
)
from spacepackets.ccsds.tm_frame import TmTransferFrame

from Utils.Framing.ccsds_framing import FHP_NO_PACKET_START, TmDeframer, TmFramer
from Utils.Framing.problems import ProblemReason
from Utils.Framing.space_packet import SpacePacketHeader
from Utils.Framing.stream import GDS_KEEPALIVE

from .gds import chunked, feed_all, gds_ccsds, gds_deframe_stream

DATA_FIELD = 1024 - 6 - 2


@pytest.fixture
def no_gds_warnings(capsys, caplog):
    """The GDS reports CRC, loss and sequence trouble on stderr or its logger: demand silence."""
    caplog.set_level(logging.WARNING)
    yield
    assert "[WARNING]" not in capsys.readouterr().err
    assert [r for r in caplog.records if r.levelno >= logging.WARNING] == []


def tlm(n: int, size: int, descriptor: int = 1) -> bytes:
    return descriptor.to_bytes(2, "big") + bytes([n % 256]) * (size - 2)


def test_spanning_packet_and_keepalives_deframe_with_gds(no_gds_warnings):
    framer = TmFramer()
    packets = [tlm(1, 3000), tlm(2, 20, descriptor=2), tlm(3, 3000, descriptor=3), tlm(4, 11)]
    frames = [framer.frame(p) for p in packets]
    assert [len(f) // 1024 for f in frames] == [3, 1, 3, 1]
    stream = b"".join(f + GDS_KEEPALIVE for f in frames)
    assert gds_deframe_stream(gds_ccsds(), chunked(stream, [700, 1, 3000])) == packets


def test_several_packets_per_frame_deframe_with_gds(no_gds_warnings):
    framer = TmFramer()
    packets = [tlm(n, 37 + n, descriptor=n % 3) for n in range(60)]
    stream = b"".join(framer.frame(p, flush=False) for p in packets) + framer.flush()
    assert len(stream) // 1024 < len(packets) // 10
    assert gds_deframe_stream(gds_ccsds(), [stream]) == packets
    assert framer.pending == 0 and framer.flush() == b""


# The leftover room after a packet ranges over the cases where an idle packet fits (>= 7 bytes) and
# where it does not (1..6 bytes: the idle packet spans into one more frame).
@pytest.mark.parametrize("room", range(0, 9))
def test_idle_fill_for_every_leftover_room(room, no_gds_warnings):
    framer = TmFramer()
    packets = [tlm(1, DATA_FIELD - 6 - room), tlm(2, 10), tlm(3, 2500)]
    stream = b"".join(framer.frame(p) for p in packets)
    assert gds_deframe_stream(gds_ccsds(), [stream]) == packets
    assert TmDeframer().feed(stream) == packets
    first_call_frames = 2 if 1 <= room <= 6 else 1
    assert len(framer.frame(tlm(4, 10))) == 1024
    assert framer.frames_sent == first_call_frames + 1 + 3 + 1


@pytest.mark.parametrize("frame_size", [22, 64, 255, 2048])
def test_configurable_frame_size_with_gds(frame_size, no_gds_warnings):
    framer = TmFramer(frame_size=frame_size)
    packets = [tlm(n, size) for n, size in enumerate([3, 50, 300, 1500, 4000])]
    stream = b"".join(framer.frame(p) for p in packets)
    assert len(stream) % frame_size == 0
    assert gds_deframe_stream(gds_ccsds(frame_size=frame_size), chunked(stream, [97])) == packets
    assert TmDeframer(frame_size=frame_size).feed(stream) == packets


def test_scid_and_vcid_with_gds(no_gds_warnings):
    framer = TmFramer(scid=0x2AB, vcid=7)
    stream = framer.frame(tlm(1, 100))
    assert gds_deframe_stream(gds_ccsds(scid=0x2AB, vcid=7), [stream]) == [tlm(1, 100)]
    assert gds_deframe_stream(gds_ccsds(scid=0x2AB, vcid=1), [stream]) == []
    assert gds_deframe_stream(gds_ccsds(), [stream]) == []


def test_frame_fields_parse_with_spacepackets():
    framer = TmFramer()
    stream = framer.frame(tlm(1, 2000)) + framer.frame(tlm(2, 5000))
    frames = [
        TmTransferFrame.unpack(stream[i : i + 1024], 1024, True)
        for i in range(0, len(stream), 1024)
    ]
    headers = [f.primary_header for f in frames]
    assert [h.master_ch_frame_count for h in headers] == list(range(len(frames)))
    assert [h.vc_frame_count for h in headers] == list(range(len(frames)))
    assert {(h.master_channel_id.spacecraft_id, h.vc_id, h.ocf_flag) for h in headers} == {
        (0x44, 1, False)
    }
    statuses = [h.frame_datafield_status for h in headers]
    assert {
        (s.secondary_header_flag, s.sync_flag, s.packet_order_flag, s.segment_len_id)
        for s in statuses
    } == {(False, False, False, 3)}
    # Packet 1 (2006 bytes) ends 990 bytes into frame 1, where idle fill starts; packet 2 (5006
    # bytes) fills frames 2..5 and ends 942 bytes into frame 6.
    assert [s.first_header_pointer for s in statuses] == (
        [0, 2006 - DATA_FIELD, 0] + [FHP_NO_PACKET_START] * 3 + [5006 - 4 * DATA_FIELD]
    )
    first = SpacePacketHeader.unpack(frames[0].data_field[:6])
    assert (first.apid, first.seq_count, first.packet_len) == (1, 0, 2006)
    assert frames[0].data_field[6:8] == b"\x00\x01"  # the descriptor stays inside the data field


def test_sequence_count_per_apid():
    framer = TmFramer()
    stream = b"".join(framer.frame(tlm(0, 10, descriptor=d)) for d in [1, 1, 2, 1, 2])
    counts = [
        (
            SpacePacketHeader.unpack(stream[i + 6 : i + 12]).apid,
            SpacePacketHeader.unpack(stream[i + 6 : i + 12]).seq_count,
        )
        for i in range(0, len(stream), 1024)
    ]
    assert counts == [(1, 0), (1, 1), (2, 0), (1, 2), (2, 1)]


def test_gds_frame_aggregator_accepts_our_frames():
    framer = TmFramer()
    stream = framer.frame(tlm(1, 3000)) + framer.frame(tlm(2, 5))
    aggregator = TmFrameAggregatorFramerDeframer(frame_size=1024, scid=0x44)
    frames, remaining, discarded = aggregator.deframe_all(GDS_KEEPALIVE + stream, no_copy=False)
    assert b"".join(frames) == stream and remaining == b"" and discarded == GDS_KEEPALIVE


def test_framer_rejects_what_the_gds_cannot_read():
    with pytest.raises(ValueError):
        TmFramer(vcid=8)  # the GDS TM deframer reads 3 VCID bits
    with pytest.raises(ValueError):
        TmFramer(frame_size=21)
    with pytest.raises(ValueError):
        TmFramer(frame_size=2049)
    with pytest.raises(ValueError):
        TmFramer().frame(b"\x07\xff" + bytes(4))  # idle APID
    with pytest.raises(ValueError):
        TmFramer().frame(b"\x01")  # no descriptor
    with pytest.raises(ValueError):
        TmFramer().frame(b"\x00\x01" + bytes(65535))


def test_random_traffic_agrees_with_gds(no_gds_warnings):
    rng = random.Random(1234)
    framer = TmFramer(frame_size=256)
    packets, stream = [], b""
    for _ in range(300):
        packet = tlm(
            rng.randrange(256),
            rng.choice([2, 3, 30, 250, 251, 252, 700]),
            rng.choice([1, 2, 4, 5]),
        )
        packets.append(packet)
        stream += framer.frame(packet, flush=rng.random() < 0.3)
    stream += framer.flush()
    assert framer.frames_sent > 256  # both 8-bit frame counts wrap
    sizes = [rng.randrange(1, 600) for _ in range(50)]
    assert gds_deframe_stream(gds_ccsds(frame_size=256), chunked(stream, sizes)) == packets
    ours = TmDeframer(frame_size=256)
    assert feed_all(ours, chunked(stream, sizes)) == packets
    assert ours.problems == []


def reasons(deframer):
    return [p.reason for p in deframer.problems]


def frames_of(stream: bytes, size: int = 1024) -> list[bytes]:
    return [stream[i : i + size] for i in range(0, len(stream), size)]


def test_deframer_frame_loss_drops_spanning_packet_only():
    framer = TmFramer()
    a, b, c = tlm(1, 3000), tlm(2, 50), tlm(3, 10)
    frames = frames_of(framer.frame(a) + framer.frame(b) + framer.frame(c))
    deframer = TmDeframer()
    assert deframer.feed(b"".join(frames[:1] + frames[2:])) == [b, c]
    assert reasons(deframer) == [ProblemReason.FRAME_LOSS]
    assert deframer.stats.frame_losses == 1


def test_deframer_attaches_mid_packet():
    framer = TmFramer()
    frames = frames_of(framer.frame(tlm(1, 3000)) + framer.frame(tlm(2, 50)))
    deframer = TmDeframer()
    assert deframer.feed(b"".join(frames[1:])) == [tlm(2, 50)]
    assert deframer.problems == []


def test_deframer_bad_crc_wrong_ids_and_garbage():
    ours = TmFramer()
    bad = bytearray(ours.frame(tlm(1, 10)))
    bad[500] ^= 0xFF
    stream = (
        bytes(bad)
        + TmFramer(scid=0x45).frame(tlm(2, 10))
        + TmFramer(vcid=2).frame(tlm(3, 10))
        + b"\xff" * 5
        + ours.frame(tlm(4, 10))
    )
    deframer = TmDeframer()
    assert deframer.feed(stream) == [tlm(4, 10)]
    found = reasons(deframer)
    for reason in (
        ProblemReason.CRC_ERROR,
        ProblemReason.WRONG_SCID,
        ProblemReason.WRONG_VCID,
        ProblemReason.GARBAGE,
    ):
        assert reason in found
    # The damaged frame was the first on the channel, so nothing tells the good one (count 1)
    # followed a loss.
    assert ProblemReason.FRAME_LOSS not in found


def test_deframer_memory_bounded():
    deframer = TmDeframer()
    for i in range(100):
        deframer.feed(bytes([0x00, 0x00, 0, 0, 0x18, 0x00]) + bytes([i]) * 3000)
        assert deframer.buffered <= 1024
