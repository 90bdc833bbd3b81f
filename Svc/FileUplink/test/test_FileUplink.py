"""Tester-based unit tests of Svc.FileUplink, fed with packets built by the GDS's own classes."""
from __future__ import annotations

import errno
import os
import queue
import random

import pytest
from fprime_gds.common.data_types.file_data import (
    CancelPacketData, DataPacketData, EndPacketData, FilePacketType, StartPacketData)
from fprime_gds.common.encoders.file_encoder import FileEncoder
from fprime_gds.common.files.helpers import CFDPChecksum
from fprime_gds.common.files.uplinker import FileUplinker
from fprime_gds.common.handlers import DataHandler

from Fw.component import QueueFullAssert
from Fw.packets import apid, descriptor_codec
from Fw.runtime import Runtime
from Fw.tester import tester_for
from Utils.FilePacket.checksum import checksum
from Utils.FilePacket.packets import DataPacket, EndPacket, StartPacket, encode
from Svc.FileUplink.FileUplink import Coverage, FileUplink

BASE = 0x800
GDS_GROUND_HEADER = 8  # the GDS encoder's 0x5A5A5A5A | length prefix, stripped before framing


@pytest.fixture
def storage(tmp_path):
    root = tmp_path / "storage"
    return root


@pytest.fixture
def t(storage):
    component = FileUplink("fileUplink", BASE, queue_depth=10)
    component.configure(storage_root=storage)
    return tester_for(component)


def gds_wire(packet) -> bytes:
    return FileEncoder().encode_api(packet)[GDS_GROUND_HEADER:]


def gds_packets(data: bytes, destination: str, chunk: int = 256, source: str = "/ground/up.bin"):
    """The packets of one file exactly as the GDS uplinker builds them (START 0, DATA 1.., END)."""
    out = [gds_wire(StartPacketData(0, len(data), source, destination))]
    cfdp = CFDPChecksum()
    seq = 1
    for offset in range(0, len(data), chunk):
        piece = data[offset:offset + chunk]
        cfdp.update(piece, offset)
        out.append(gds_wire(DataPacketData(seq, offset, piece)))
        seq += 1
    out.append(gds_wire(EndPacketData(seq, cfdp.value)))
    return out


def send(t, *wires, port="comIn"):
    for wire in wires:
        if port == "comIn":
            t.invoke_to_comIn(0, wire, 0)
        else:
            t.invoke_to_bufferSendIn(0, wire)
        t.dispatchAll()


def leftovers(root) -> list[str]:
    """Everything stored under the root (temporary files included), relative names."""
    if not root.exists():
        return []
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())


def warning_names(t) -> list[str]:
    return [e.name for e in t.events if e.severity.startswith("WARNING")]


# ---------------------------------------------------------------------------- good files
def test_multi_chunk_random_file_is_stored_byte_identical(t, storage):
    data = random.Random(1234).randbytes(256 * 40 + 77)
    wires = gds_packets(data, "/seq/image.bin")
    send(t, *wires)
    assert (storage / "seq" / "image.bin").read_bytes() == data
    t.assert_events_FileReceived(0, "/seq/image.bin")
    t.assert_events_size(1)
    assert t.events[0].text == "Received file /seq/image.bin"
    assert leftovers(storage) == ["seq/image.bin"]
    t.assert_tlm_FilesReceived(0, 1)
    t.assert_tlm_PacketsReceived_size(len(wires))
    assert t.tlm_named("PacketsReceived")[-1].value == len(wires)
    t.assert_tlm_Warnings_size(0)


def test_buffer_port_receives_files_too(t, storage):
    data = random.Random(7).randbytes(1000)
    send(t, *gds_packets(data, "b.bin"), port="bufferSendIn")
    assert (storage / "b.bin").read_bytes() == data
    t.assert_events_FileReceived(0, "b.bin")


def test_empty_file(t, storage):
    send(t, *gds_packets(b"", "/empty.txt"))
    assert (storage / "empty.txt").read_bytes() == b""
    t.assert_events_FileReceived(0, "/empty.txt")


def test_unaligned_chunks_and_our_own_encoder(t, storage):
    data = random.Random(3).randbytes(1003)
    wires = [encode(StartPacket(0, len(data), "src", "odd.bin"))]
    offsets = [0, 3, 10, 401, 402, 999, 1003]
    for seq, (a, b) in enumerate(zip(offsets, offsets[1:]), start=1):
        wires.append(encode(DataPacket(seq, a, data[a:b])))
    wires.append(encode(EndPacket(len(offsets), checksum(data))))
    send(t, *wires)
    assert (storage / "odd.bin").read_bytes() == data


def test_existing_file_is_replaced_only_by_a_verified_one(t, storage):
    storage.mkdir(parents=True, exist_ok=True)
    (storage / "cfg.bin").write_bytes(b"old version")
    wires = gds_packets(b"new version!", "cfg.bin")
    bad_end = gds_wire(EndPacketData(2, 0x1234))
    send(t, *wires[:-1], bad_end)
    assert (storage / "cfg.bin").read_bytes() == b"old version"
    send(t, *wires)
    assert (storage / "cfg.bin").read_bytes() == b"new version!"


def test_partial_file_never_appears_under_its_final_name(t, storage):
    data = random.Random(9).randbytes(256 * 4)
    wires = gds_packets(data, "d/partial.bin")
    send(t, *wires[:3])
    final = storage / "d" / "partial.bin"
    assert not final.exists()
    temp = t.component.transfer.temp
    assert temp.exists() and temp.name.startswith(".")
    # Out of any commanded name's reach: in the component's own work folder.
    assert temp.parent == t.component.partial_dir and temp.parent.name.startswith(".fsw-")
    send(t, *wires[3:])
    assert final.read_bytes() == data
    assert leftovers(storage) == ["d/partial.bin"]


def test_unfinished_file_from_a_reboot_is_discarded_at_start(storage):
    data = random.Random(11).randbytes(700)
    wires = gds_packets(data, "r.bin")
    first = tester_for(FileUplink("fileUplink", BASE))
    first.component.configure(storage_root=storage)
    send(first, *wires[:2])
    assert len(leftovers(storage)) == 1
    # A reboot: the component's memory is gone, its half-written temporary file is not.
    second = tester_for(FileUplink("fileUplink", BASE))
    second.component.configure(storage_root=storage)
    second.assert_events_UnfinishedFilesDiscarded(0, 1)
    assert leftovers(storage) == []
    send(second, *wires)
    assert (storage / "r.bin").read_bytes() == data
    assert leftovers(storage) == ["r.bin"]


def test_the_gds_uplinker_paces_on_its_own_handshake_and_the_file_arrives(t, storage, tmp_path):
    """Drives the GDS's FileUplinker class itself. It sends the next packet only when it gets
    back the handshake (FW_PACKET_HAND + the packet) that the GDS's comm layer loops back after
    writing to the link, so the flight side sends nothing back."""
    data = random.Random(42).randbytes(256 * 12 + 5)
    up_copy = tmp_path / "uplink-copy.bin"   # the GDS deletes its copy when done
    up_copy.write_bytes(data)
    sent: queue.Queue = queue.Queue()

    class Link(DataHandler):
        def __init__(self):
            self.last = None

        def data_callback(self, encoded, sender=None):
            self.last = encoded[GDS_GROUND_HEADER:]

    link = Link()

    class Uplinker(FileUplinker):
        def send(self, packet_data, handshake=True):
            super().send(packet_data, handshake)
            sent.put(link.last)  # after the uplinker has noted which handshake it expects

    encoder = FileEncoder()
    encoder.register(link)
    uplinker = Uplinker(encoder, chunk=256, timeout=5, cooldown=0)
    try:
        uplinker.enqueue(str(up_copy), "/gds/uplinked.bin")
        start = sent.get(timeout=5)
        # Without a handshake the GDS sends nothing more.
        with pytest.raises(queue.Empty):
            sent.get(timeout=0.2)
        wire = start
        while True:
            send(t, wire)
            kind = wire[len(descriptor_codec().serialize(0))]
            # The GDS's own loopback: handshake = FW_PACKET_HAND descriptor + the packet; its
            # distributor strips the descriptor before the uplinker sees it.
            uplinker.data_callback(wire)
            if kind == FilePacketType.END.value:
                break
            wire = sent.get(timeout=5)
    finally:
        uplinker.exit()
    assert (storage / "gds" / "uplinked.bin").read_bytes() == data
    t.assert_events_FileReceived(0, "/gds/uplinked.bin")
    assert warning_names(t) == []


# ----------------------------------------------------------------------------- bad inputs
def test_bad_checksum(t, storage):
    data = b"payload bytes"
    wires = gds_packets(data, "x.bin")
    send(t, *wires[:-1], gds_wire(EndPacketData(2, checksum(data) ^ 1)))
    t.assert_events_BadChecksum(0, "x.bin", checksum(data), checksum(data) ^ 1)
    assert "computed 0x" in t.events[0].text
    t.assert_events_FileReceived_size(0)
    assert leftovers(storage) == []
    t.assert_tlm_Warnings(0, 1)


def test_corrupted_data_is_caught_by_the_checksum(t, storage):
    data = random.Random(5).randbytes(600)
    wires = gds_packets(data, "c.bin")
    corrupt = bytearray(wires[2])
    corrupt[-1] ^= 0x40  # one bit of the second DATA packet's payload
    send(t, wires[0], wires[1], bytes(corrupt), *wires[3:])
    t.assert_events_BadChecksum_size(1)
    assert leftovers(storage) == []


def test_data_and_end_without_start(t, storage):
    send(t, gds_wire(DataPacketData(1, 0, b"abc")), gds_wire(EndPacketData(2, 0)))
    t.assert_events_PacketWithoutStart(0, "DATA", 1)
    t.assert_events_PacketWithoutStart(1, "END", 2)
    assert t.events[0].text == "Received DATA packet 1 with no file in progress"
    assert leftovers(storage) == []
    t.assert_tlm_Warnings(1, 2)


def test_packets_after_a_finished_file_have_no_start(t, storage):
    wires = gds_packets(b"abc", "f.bin")
    send(t, *wires)
    send(t, wires[1])
    t.assert_events_PacketWithoutStart(0, "DATA", 1)


def test_out_of_order_data_is_placed_by_offset_and_the_file_completes(t, storage):
    data = random.Random(8).randbytes(256 * 5)
    wires = gds_packets(data, "o.bin")
    reordered = [wires[0], wires[1], wires[3], wires[2], wires[4], wires[5], wires[6]]
    send(t, *reordered)
    t.assert_events_PacketOutOfOrder(0, 3, 1)
    t.assert_events_PacketOutOfOrder(1, 2, 3)
    t.assert_events_PacketOutOfOrder(2, 4, 2)
    assert (storage / "o.bin").read_bytes() == data
    t.assert_events_FileReceived(0, "o.bin")


def test_missing_data_packet_fails_with_a_size_mismatch(t, storage):
    data = random.Random(8).randbytes(256 * 3)
    wires = gds_packets(data, "m.bin")
    send(t, wires[0], wires[1], wires[3], wires[4])
    t.assert_events_PacketOutOfOrder(0, 3, 1)
    t.assert_events_FileSizeMismatch(0, "m.bin", 768, 512)
    t.assert_events_FileReceived_size(0)
    assert leftovers(storage) == []


def test_duplicate_data_is_dropped_and_the_file_completes(t, storage):
    data = random.Random(2).randbytes(256 * 3)
    wires = gds_packets(data, "dup.bin")
    send(t, wires[0], wires[1], wires[2], wires[2], wires[1], *wires[3:])
    t.assert_events_PacketDuplicate(0, 2)
    t.assert_events_PacketDuplicate(1, 1)
    t.assert_events_PacketOutOfOrder_size(0)
    assert (storage / "dup.bin").read_bytes() == data


def test_duplicate_with_other_content_does_not_overwrite(t, storage):
    data = bytes(range(256)) * 2
    wires = gds_packets(data, "d2.bin")
    forged = gds_wire(DataPacketData(1, 0, b"\xee" * 256))
    send(t, wires[0], wires[1], forged, *wires[2:])
    t.assert_events_PacketDuplicate(0, 1)
    assert (storage / "d2.bin").read_bytes() == data


def test_cancel_discards_the_file(t, storage):
    data = random.Random(4).randbytes(256 * 3)
    wires = gds_packets(data, "can.bin")
    send(t, *wires[:2], gds_wire(CancelPacketData(2)))
    t.assert_events_UplinkCanceled(0, "can.bin")
    assert t.events[0].severity == "WARNING_LO"
    assert leftovers(storage) == []
    # The rest of the file has no START any more.
    send(t, wires[2])
    t.assert_events_PacketWithoutStart(0, "DATA", 2)
    assert leftovers(storage) == []


def test_cancel_with_nothing_in_progress(t):
    send(t, gds_wire(CancelPacketData(0)))
    t.assert_events_UplinkCanceled(0, "")


@pytest.mark.parametrize("destination,reason", [
    ("../outside.bin", "'..' escapes the storage root"),
    ("/../outside.bin", "'..' escapes the storage root"),
    ("a/../../outside.bin", "'..' escapes the storage root"),
    ("escape/outside.bin", "resolves outside the storage root (symbolic link)"),
    ("", "empty file name"),
    ("/", "names the storage root itself"),
    ("sub", "names a directory"),
])
def test_destination_outside_the_storage_root_is_rejected(t, storage, destination, reason):
    outside = storage.parent / "elsewhere"
    outside.mkdir()
    (storage / "sub").mkdir(parents=True)
    os.symlink(outside, storage / "escape")
    send(t, *gds_packets(b"data" * 100, destination))
    t.assert_events_DestinationRejected(0, destination, reason)
    # The rejected file's DATA and END are dropped without a warning each.
    t.assert_events_size(1)
    t.assert_tlm_Warnings(0, 1)
    assert leftovers(storage) == []
    assert list(outside.iterdir()) == []
    assert not (storage.parent / "outside.bin").exists()


def test_absolute_destination_rejected_when_so_configured(storage):
    t = tester_for(FileUplink("fileUplink", BASE))
    t.component.configure(storage_root=storage, absolute_paths="reject")
    send(t, *gds_packets(b"abc", "/abs.bin"))
    t.assert_events_DestinationRejected(
        0, "/abs.bin", "absolute path (only names relative to the storage root are accepted)")
    assert leftovers(storage) == []
    send(t, *gds_packets(b"abc", "rel.bin"))
    assert (storage / "rel.bin").read_bytes() == b"abc"
    with pytest.raises(ValueError):
        t.component.configure(storage_root=storage, absolute_paths="maybe")


def test_disk_full_while_writing(t, storage):
    wires = gds_packets(random.Random(6).randbytes(256 * 4), "full.bin")
    calls = []

    def full_disk(fd, data, offset):
        calls.append(offset)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        os.pwrite(fd, data, offset)

    t.component._write_at = full_disk
    send(t, *wires)
    t.assert_events_FileWriteError(0, "full.bin",
                                   "writing 256 bytes at 256: No space left on device")
    t.assert_events_size(1)   # the rest of the file is dropped quietly
    assert leftovers(storage) == []
    # The next file goes through.
    t.component._write_at = FileUplink._write_at.__get__(t.component)
    send(t, *gds_packets(b"next", "next.bin"))
    assert (storage / "next.bin").read_bytes() == b"next"


def test_disk_full_at_start(t, storage):
    def no_space(fd, size):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    t.component._reserve = no_space
    send(t, *gds_packets(b"x" * 5000, "big.bin"))
    t.assert_events_FileWriteError(0, "big.bin",
                                   "cannot reserve 5000 bytes: No space left on device")
    t.assert_events_size(1)
    assert leftovers(storage) == []


def test_space_is_reserved_at_start(t, storage):
    wires = gds_packets(bytes(4096), "res.bin")
    send(t, wires[0])
    assert os.stat(t.component.transfer.temp).st_size == 4096


def test_sync_failure_at_end(t, storage):
    def failing_sync(fd):
        raise OSError(errno.EIO, os.strerror(errno.EIO))

    t.component._sync = failing_sync
    send(t, *gds_packets(b"abc", "io.bin"))
    t.assert_events_FileWriteError(0, "io.bin", "syncing: Input/output error")
    assert leftovers(storage) == []


def test_directory_that_cannot_be_created(t, storage):
    storage.mkdir(parents=True, exist_ok=True)
    (storage / "plain").write_bytes(b"a regular file")
    send(t, *gds_packets(b"abc", "plain/x.bin"))
    t.assert_events_FileOpenError(0, "plain/x.bin", "creating its directory: File exists")
    t.assert_events_size(1)
    assert leftovers(storage) == ["plain"]


def test_unconfigured_component_stores_nothing(tmp_path):
    t = tester_for(FileUplink("fileUplink", BASE))
    send(t, *gds_packets(b"abc", "x.bin"))
    t.assert_events_FileOpenError(0, "x.bin", "no storage root configured")
    t.assert_events_size(1)


def test_data_beyond_the_declared_size(t, storage):
    wires = gds_packets(b"A" * 300, "b.bin")
    send(t, wires[0], gds_wire(DataPacketData(1, 0, b"A" * 256)),
         gds_wire(DataPacketData(2, 256, b"A" * 60)),
         gds_wire(EndPacketData(3, checksum(b"A" * 316))))
    t.assert_events_PacketOutOfBounds(0, 2, "b.bin", 256, 60)
    t.assert_events_FileSizeMismatch(0, "b.bin", 300, 256)
    assert leftovers(storage) == []


def test_end_before_all_data(t, storage):
    data = b"B" * 1000
    wires = gds_packets(data, "short.bin")
    send(t, wires[0], wires[1], gds_wire(EndPacketData(2, checksum(data))))
    t.assert_events_FileSizeMismatch(0, "short.bin", 1000, 256)
    assert leftovers(storage) == []


def test_start_while_receiving_interrupts_the_first_file(t, storage):
    first = gds_packets(b"1" * 600, "first.bin")
    second = gds_packets(b"2" * 600, "second.bin")
    send(t, *first[:2], *second)
    t.assert_events_UplinkInterrupted(0, "first.bin", "second.bin")
    t.assert_events_FileReceived(0, "second.bin")
    assert leftovers(storage) == ["second.bin"]


@pytest.mark.parametrize("wire,reason", [
    (b"\x00", "packet descriptor"),
    (descriptor_codec().serialize(apid("FW_PACKET_FILE")) + b"\x01\x00", "ends inside its header"),
    (descriptor_codec().serialize(apid("FW_PACKET_FILE")) + b"\x07\x00\x00\x00\x00",
     "unknown file packet type 7"),
])
def test_undecodable_packets(t, wire, reason):
    send(t, wire)
    t.assert_events_DecodeError_size(1)
    assert reason in t.events[0].args[0]
    t.assert_tlm_PacketsReceived(0, 1)
    t.assert_tlm_Warnings(0, 1)


def test_packet_of_another_kind(t):
    wire = descriptor_codec().serialize(apid("FW_PACKET_COMMAND")) + b"\x00\x00\x00\x01"
    send(t, wire)
    t.assert_events_InvalidPacketReceived(0, apid("FW_PACKET_COMMAND"))


def test_malformed_packet_mid_transfer_is_caught_at_end(t, storage):
    data = random.Random(10).randbytes(256 * 3)
    wires = gds_packets(data, "mal.bin")
    send(t, wires[0], wires[1], wires[2][:-10], *wires[3:])
    t.assert_events_DecodeError_size(1)
    t.assert_events_FileSizeMismatch(0, "mal.bin", 768, 512)
    assert leftovers(storage) == []


def test_warnings_are_throttled_per_file_but_all_counted(t, storage):
    wires = gds_packets(b"z" * 300, "thr.bin")
    send(t, wires[0], wires[1], *[wires[1]] * 25)
    t.assert_events_PacketDuplicate_size(20)
    assert t.tlm_named("Warnings")[-1].value == 25
    # A new file gets a fresh allowance.
    send(t, *gds_packets(b"y", "thr2.bin")[:1], *[gds_packets(b"y", "thr2.bin")[1]] * 2)
    t.assert_events_PacketDuplicate_size(21)
    t.assert_events_UplinkInterrupted(0, "thr.bin", "thr2.bin")


# ------------------------------------------------------------------------------- helpers
def test_coverage_merges_ranges():
    c = Coverage()
    for a, b in [(0, 10), (20, 30), (10, 20), (5, 25), (40, 41), (39, 40), (100, 100)]:
        c.add(a, b)
    assert c.ranges == [(0, 30), (39, 41)]
    assert c.total == 32


def test_temporary_file_that_cannot_be_created(t, storage):
    final = storage / "t.bin"
    work = t.component.partial_dir
    work.rmdir()
    work.write_bytes(b"")   # the work folder became a file: no temporary file can go there
    send(t, *gds_packets(b"abc", "t.bin"))
    t.assert_events_FileOpenError(0, "t.bin", "creating its temporary file: Not a directory")
    assert not final.exists()


def test_active_thread_takes_a_burst_larger_than_its_queue_without_loss(storage):
    """The link may hand over many packets before the component's thread runs: the ports
    are `block`, so a full queue holds the sender back (each call returns only once its packet
    is in the queue, which never holds more than its 4) instead of dropping one."""
    runtime = Runtime()
    component = FileUplink("fileUplink", BASE, queue_depth=4)
    component.configure(storage_root=storage)
    t = tester_for(component, runtime)
    component.start(runtime)
    taken = []
    dispatch = component.dispatch_one
    component.dispatch_one = lambda: taken.append(1) or dispatch()
    data = random.Random(99).randbytes(256 * 30)
    wires = gds_packets(data, "burst.bin")
    held = []

    def link():   # the sender, on a thread of its own (the router's caller: the link's reader)
        for sent, wire in enumerate(wires, 1):
            t.invoke_to_comIn(0, wire, 0)
            held.append(sent - len(taken))
    runtime.thread(link)
    runtime.run_for(1_000)
    assert (storage / "burst.bin").read_bytes() == data
    assert len(wires) > 30 and max(held) == 4 and component.queue.high_water == 4
    assert component.queue.blocked_puts >= len(wires) - 4
    assert warning_names(t) == []


def test_a_burst_from_a_caller_that_cannot_wait_asserts(storage):
    """F Prime asserts where a blocking send cannot block: a direct call on no thread finds
    the queue full at the fifth packet; the four queued ones are still taken."""
    runtime = Runtime()
    component = FileUplink("fileUplink", BASE, queue_depth=4)
    component.configure(storage_root=storage)
    t = tester_for(component, runtime)
    component.start(runtime)
    wires = gds_packets(random.Random(98).randbytes(256 * 10), "burst.bin")
    for wire in wires[:4]:
        t.invoke_to_comIn(0, wire, 0)
    with pytest.raises(QueueFullAssert, match="fileUplink: queue full .depth 4. at `block` "
                                              "port comIn"):
        t.invoke_to_comIn(0, wires[4], 0)
    runtime.run_for(1_000)
    assert len(component.queue) == 0 and warning_names(t) == []
