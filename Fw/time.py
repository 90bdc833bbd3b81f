"""F Prime time tags."""
from __future__ import annotations

import struct
from dataclasses import dataclass

_TIME = struct.Struct(">HBII")

TB_NONE = 0
TB_PROC_TIME = 1
TB_WORKSTATION_TIME = 2
TB_DONT_CARE = 0xFFFF


@dataclass(frozen=True, order=True)
class Time:
    """An F Prime time tag: time base, context, seconds, microseconds."""
    seconds: int = 0
    useconds: int = 0
    base: int = TB_NONE
    context: int = 0

    SIZE = _TIME.size

    @classmethod
    def from_microseconds(cls, total_us: int, base: int = TB_NONE, context: int = 0) -> "Time":
        seconds, useconds = divmod(int(total_us), 1_000_000)
        return cls(seconds, useconds, base, context)

    @property
    def microseconds(self) -> int:
        return self.seconds * 1_000_000 + self.useconds

    def serialize(self) -> bytes:
        return _TIME.pack(self.base, self.context, self.seconds, self.useconds)

    @classmethod
    def deserialize(cls, buf: bytes, offset: int = 0) -> tuple["Time", int]:
        base, context, seconds, useconds = _TIME.unpack_from(buf, offset)
        return cls(seconds, useconds, base, context), offset + _TIME.size

    def __str__(self) -> str:
        return f"{self.seconds}.{self.useconds:06d}"
