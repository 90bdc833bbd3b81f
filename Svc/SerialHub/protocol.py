"""The hub's messages on the byte link, each framed with the fprime framing (start word,
length, CRC32) so the receiver resynchronises after lost or corrupted bytes.

    COMMAND   kind | opcode | cmdSeq | argument bytes
    RESPONSE  kind | opcode | cmdSeq | Fw.CmdResponse
    PACKET    kind | port U8 | F Prime packet
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

from Fw.packets import opcode_codec, type_codec
from Fw.types import SerializationError

COMMAND, RESPONSE, PACKET = 1, 2, 3
_SEQ = struct.Struct(">I")


@dataclass(frozen=True)
class Message:
    kind: int
    opcode: int = 0
    cmd_seq: int = 0
    payload: bytes = b""       # command arguments or an F Prime packet
    response: str = ""
    port: int = 0


def _response_codec():
    return type_codec("Fw.CmdResponse")


def encode(message: Message) -> bytes:
    head = bytes([message.kind])
    if message.kind == COMMAND:
        return head + opcode_codec().serialize(message.opcode) + _SEQ.pack(message.cmd_seq) + \
            message.payload
    if message.kind == RESPONSE:
        return head + opcode_codec().serialize(message.opcode) + _SEQ.pack(message.cmd_seq) + \
            _response_codec().serialize(message.response)
    if message.kind == PACKET:
        return head + bytes([message.port]) + message.payload
    raise ValueError(f"unknown hub message kind {message.kind}")


def decode(data: bytes) -> Message:
    """A message from its bytes; SerializationError naming the problem otherwise."""
    if not data:
        raise SerializationError("empty hub message")
    kind = data[0]
    if kind in (COMMAND, RESPONSE):
        opcode, offset = opcode_codec().deserialize(data, 1, "hub opcode")
        if len(data) < offset + _SEQ.size:
            raise SerializationError("hub message ends before its command sequence number")
        (cmd_seq,) = _SEQ.unpack_from(data, offset)
        offset += _SEQ.size
        if kind == COMMAND:
            return Message(COMMAND, opcode, cmd_seq, bytes(data[offset:]))
        response, end = _response_codec().deserialize(data, offset, "hub response")
        if end != len(data):
            raise SerializationError("hub response has trailing bytes")
        return Message(RESPONSE, opcode, cmd_seq, response=response)
    if kind == PACKET:
        if len(data) < 2:
            raise SerializationError("hub packet message has no port")
        return Message(PACKET, payload=bytes(data[2:]), port=data[1])
    raise SerializationError(f"unknown hub message kind {kind}")
