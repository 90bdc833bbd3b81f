"""Tests of the sequence file parser against fprime-seqgen's output and hand-built bad files."""
from __future__ import annotations

import struct
import zlib

import pytest

from Fw.packets import build_command
from Svc.CmdSequencer import sequence_file as sf

GOOD_SEQ = """\
; a comment line
R00:00:01 Rce.cmdDisp.CMD_NO_OP
R00:00:00.250000 Rce.cmdDisp.CMD_NO_OP_STRING "hi there"
A2026-001T00:01:00.5 Rce.cmdDisp.CMD_TEST_CMD_1 -3, 2.5, 7
"""


def pack_file(records: bytes, count: int, time_base: int = 0xFFFF, context: int = 0xFF,
              size: int | None = None, crc: int | None = None) -> bytes:
    """A sequence file built field by field (independently of the module under test)."""
    size = len(records) + 4 if size is None else size
    data = struct.pack(">IIHB", size, count, time_base, context) + records
    crc = zlib.crc32(data) & 0xFFFFFFFF if crc is None else crc
    return data + struct.pack(">I", crc)


def pack_record(descriptor: int, seconds: int, useconds: int, packet: bytes) -> bytes:
    return struct.pack(">BIII", descriptor, seconds, useconds, len(packet)) + packet


def test_decodes_seqgen_output(seqgen, opcodes):
    data = seqgen(GOOD_SEQ)
    seq = sf.parse_sequence(data, "good.bin")
    assert (seq.name, seq.time_base, seq.time_context) == ("good.bin", 0xFFFF, 0xFF)
    assert seq.size == len(data) - sf.header_size()
    assert [r.number for r in seq.records] == [0, 1, 2]
    assert [r.descriptor for r in seq.records] == [sf.RELATIVE, sf.RELATIVE, sf.ABSOLUTE]
    assert [r.opcode for r in seq.records] == [
        opcodes["Rce.cmdDisp.CMD_NO_OP"], opcodes["Rce.cmdDisp.CMD_NO_OP_STRING"],
        opcodes["Rce.cmdDisp.CMD_TEST_CMD_1"]]
    assert [r.time_us for r in seq.records] == [1_000_000, 250_000,
                                                1_767_225_660 * 1_000_000 + 500_000]
    # seconds since 1970 UTC: 2026-001T00:01:00 is 60 s after 2026-01-01T00:00:00Z
    assert (seq.records[2].seconds, seq.records[2].useconds) == (1_767_225_660, 500_000)
    assert seq.records[1].args == struct.pack(">H", 8) + b"hi there"
    assert seq.records[2].args == struct.pack(">ifB", -3, 2.5, 7)
    assert seq.records[0].packet == build_command(opcodes["Rce.cmdDisp.CMD_NO_OP"], b"")


def test_encode_reproduces_seqgen_bytes(seqgen):
    data = seqgen(GOOD_SEQ)
    seq = sf.parse_sequence(data)
    again = sf.encode_sequence([(r.descriptor, r.seconds, r.useconds, r.packet)
                                for r in seq.records])
    assert again == data


def test_seqgen_timebase_option_is_kept(seqgen):
    seq = sf.parse_sequence(seqgen(GOOD_SEQ, timebase="2"))
    assert seq.time_base == 2
    assert seq.time_base_matches(2) and not seq.time_base_matches(3)
    assert sf.parse_sequence(seqgen(GOOD_SEQ)).time_base_matches(3)  # TB_DONT_CARE


def test_empty_sequence_is_valid(seqgen):
    seq = sf.parse_sequence(seqgen("; nothing to do\n"))
    assert seq.records == ()


def test_load_names_the_file(tmp_path, seqgen):
    path = tmp_path / "a.bin"
    path.write_bytes(seqgen(GOOD_SEQ))
    assert sf.load_sequence(path, name="/a.bin").name == "/a.bin"
    assert len(sf.load_sequence(path).records) == 3


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(sf.FileReadFailure) as missing:
        sf.load_sequence(tmp_path / "none.bin")
    assert missing.value.missing and missing.value.stage == sf.READ
    with pytest.raises(sf.FileReadFailure) as directory:
        sf.load_sequence(tmp_path)
    assert not directory.value.missing
    assert "directory" in directory.value.reason.lower()


def test_size_limit(tmp_path, seqgen):
    data = seqgen(GOOD_SEQ)
    path = tmp_path / "a.bin"
    path.write_bytes(data)
    with pytest.raises(sf.FileTooLarge) as error:
        sf.load_sequence(path, max_size=len(data) - 1)
    assert (error.value.size, error.value.limit) == (len(data), len(data) - 1)
    assert len(sf.load_sequence(path, max_size=len(data)).records) == 3


def test_short_header():
    with pytest.raises(sf.SequenceFileError) as error:
        sf.parse_sequence(b"\x00\x00\x00\x04\x00")
    assert error.value.stage == sf.HEADER


@pytest.mark.parametrize("change", [+1, -1])
def test_size_field_must_match_file(change):
    packet = build_command(0x100, b"")
    records = pack_record(sf.RELATIVE, 0, 0, packet)
    data = pack_file(records, 1, size=len(records) + 4 + change)
    with pytest.raises(sf.SequenceFileError) as error:
        sf.parse_sequence(data)
    assert error.value.stage == sf.FILE_SIZE
    assert f"{len(records) + 4 + change} bytes" in error.value.reason


def test_truncated_file_is_a_size_error(seqgen):
    data = seqgen(GOOD_SEQ)
    with pytest.raises(sf.SequenceFileError) as error:
        sf.parse_sequence(data[:-3])
    assert error.value.stage == sf.FILE_SIZE


def test_no_room_for_crc():
    data = struct.pack(">IIHB", 2, 0, 0xFFFF, 0xFF) + b"\x00\x00"
    with pytest.raises(sf.SequenceFileError) as error:
        sf.parse_sequence(data)
    assert error.value.stage == sf.FILE_SIZE and "CRC" in error.value.reason


def test_crc_mismatch_reports_both_values(seqgen):
    data = bytearray(seqgen(GOOD_SEQ))
    data[20] ^= 0x01
    with pytest.raises(sf.CrcMismatch) as error:
        sf.parse_sequence(bytes(data))
    assert error.value.stored == struct.unpack(">I", data[-4:])[0]
    assert error.value.computed == zlib.crc32(bytes(data[:-4])) & 0xFFFFFFFF
    assert error.value.stored != error.value.computed


def test_bad_descriptor():
    records = pack_record(2, 0, 0, build_command(0x100, b""))
    with pytest.raises(sf.RecordInvalid) as error:
        sf.parse_sequence(pack_file(records, 1))
    assert error.value.record == 0 and "descriptor 2" in error.value.record_reason


def test_record_header_truncated():
    good = pack_record(sf.RELATIVE, 1, 0, build_command(0x100, b""))
    with pytest.raises(sf.RecordInvalid) as error:
        sf.parse_sequence(pack_file(good + b"\x01\x00\x00", 2))
    assert error.value.record == 1 and "truncated" in error.value.record_reason


def test_record_count_beyond_data():
    good = pack_record(sf.RELATIVE, 1, 0, build_command(0x100, b""))
    with pytest.raises(sf.RecordInvalid) as error:
        sf.parse_sequence(pack_file(good, 2))
    assert error.value.record == 1 and "ends before" in error.value.record_reason


def test_command_length_beyond_data():
    packet = build_command(0x100, b"")
    record = struct.pack(">BIII", sf.RELATIVE, 0, 0, len(packet) + 5) + packet
    with pytest.raises(sf.RecordInvalid) as error:
        sf.parse_sequence(pack_file(record, 1))
    assert error.value.record == 0 and f"length {len(packet) + 5}" in error.value.record_reason


def test_not_a_command_packet():
    packet = struct.pack(">HI", 2, 0x100)   # an event packet descriptor
    with pytest.raises(sf.RecordInvalid) as error:
        sf.parse_sequence(pack_file(pack_record(sf.RELATIVE, 0, 0, packet), 1))
    assert "not a command packet" in error.value.record_reason
    with pytest.raises(sf.RecordInvalid):
        sf.parse_sequence(pack_file(pack_record(sf.RELATIVE, 0, 0, b"\x00\x00\x01"), 1))


def test_microseconds_out_of_range():
    record = pack_record(sf.RELATIVE, 0, 1_000_000, build_command(0x100, b""))
    with pytest.raises(sf.RecordInvalid) as error:
        sf.parse_sequence(pack_file(record, 1))
    assert "microseconds" in error.value.record_reason


def test_bytes_after_the_announced_records():
    good = pack_record(sf.RELATIVE, 0, 0, build_command(0x100, b""))
    with pytest.raises(sf.RecordCountMismatch) as error:
        sf.parse_sequence(pack_file(good + good, 1))
    assert (error.value.header_records, error.value.extra_bytes) == (1, len(good))
    assert error.value.stage == sf.RECORDS


def test_context_check():
    seq = sf.parse_sequence(pack_file(b"", 0, context=5))
    assert seq.time_context_matches(5) and not seq.time_context_matches(0)
    assert sf.parse_sequence(pack_file(b"", 0)).time_context_matches(7)
