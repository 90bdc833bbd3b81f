"""Svc.FileUplink: stores files the ground uplinks as F Prime file packets.

A file is written to a hidden temporary file in its destination directory and
only renamed to its final name (os.replace, atomic on POSIX) once every byte the
START packet declared has arrived and the CFDP checksum of the bytes *on disk*
matches the END packet's. Any failure removes the temporary file, so a reader of
the storage never sees a partial or corrupt file under a final name.
"""
from __future__ import annotations

import bisect
import errno
import hashlib
import logging
import os
from dataclasses import dataclass, field
from pathlib import Path

from Fw.component import component_base
from Fw.packets import apid, constant
from Svc.FilePacket.checksum import file_checksum
from Svc.FilePacket.packets import (CancelPacket, DataPacket, EndPacket, FilePacketError,
                                    StartPacket, decode, descriptor_of)
from Svc.FilePacket.storage import ABSOLUTE_POLICIES, PathRejected, resolve
from Svc.FilePacket.text import fit

log = logging.getLogger("Svc.FileUplink")

FileUplinkComponentBase = component_base("Svc.FileUplink")

IDLE, RECEIVING, DISCARDING = "IDLE", "RECEIVING", "DISCARDING"

# posix_fallocate answers these when the file system cannot reserve space; the
# transfer then goes ahead and a full disk shows up as a write error instead.
_NO_RESERVE = {errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL}


class Coverage:
    """The distinct byte ranges of a file received so far (merged, sorted)."""

    def __init__(self):
        self._starts: list[int] = []
        self._ends: list[int] = []
        self.total = 0

    def add(self, start: int, end: int) -> None:
        if start >= end:
            return
        # Ranges that overlap or touch [start, end) are merged into one.
        i = bisect.bisect_left(self._ends, start)
        j = bisect.bisect_right(self._starts, end)
        removed = 0
        if i < j:
            start = min(start, self._starts[i])
            end = max(end, self._ends[j - 1])
            removed = sum(e - s for s, e in zip(self._starts[i:j], self._ends[i:j]))
        self._starts[i:j] = [start]
        self._ends[i:j] = [end]
        self.total += (end - start) - removed

    @property
    def ranges(self) -> list[tuple[int, int]]:
        return list(zip(self._starts, self._ends))


@dataclass
class _Transfer:
    name: str                 # the destination as the START packet gave it
    path: Path                # its final host path
    temp: Path                # the temporary file being written
    fd: int
    size: int
    last_index: int
    seen: set[int] = field(default_factory=set)
    coverage: Coverage = field(default_factory=Coverage)


def temp_name(final: Path) -> Path:
    """The temporary file of `final`: hidden, in the same directory (so the rename is atomic),
    deterministic (a transfer interrupted by a reboot is overwritten by the next one) and
    short enough for any file system whatever the final name's length."""
    digest = hashlib.sha1(final.name.encode("utf-8")).hexdigest()[:12]
    return final.with_name(f".{final.name[:64]}.{digest}.uplink")


class FileUplink(FileUplinkComponentBase):
    def __init__(self, name: str, base_id: int = 0, queue_depth: int | None = None):
        super().__init__(name, base_id, queue_depth)
        self.storage_root: Path | None = None
        self.absolute_paths = "root"
        self.mode = IDLE
        self.transfer: _Transfer | None = None
        self.files_received = 0
        self.packets_received = 0
        self.warnings = 0
        self._name_size = constant("Svc.FileTransferNameSize")
        self._reason_size = constant("Svc.FileTransferReasonSize")

    def configure(self, *, storage_root: str | os.PathLike, absolute_paths: str = "root") -> None:
        """storage_root: the directory uplinked files are stored under (created if missing).
        absolute_paths: "root" maps "/a/b" to <storage_root>/a/b; "reject" refuses it."""
        if absolute_paths not in ABSOLUTE_POLICIES:
            raise ValueError(
                f"absolute_paths must be one of {ABSOLUTE_POLICIES}, got {absolute_paths!r}")
        root = Path(storage_root)
        root.mkdir(parents=True, exist_ok=True)
        self.storage_root = root
        self.absolute_paths = absolute_paths

    # ------------------------------------------------------------------ ports
    def comIn_handler(self, portNum: int, data: bytes, context: int) -> None:
        self._receive(data)

    def bufferSendIn_handler(self, portNum: int, fwBuffer: bytes) -> None:
        self._receive(fwBuffer)

    def _receive(self, data: bytes) -> None:
        self.packets_received += 1
        self.tlmWrite_PacketsReceived(self.packets_received)
        try:
            descriptor = descriptor_of(data)
        except FilePacketError as error:
            self._warn(self.log_WARNING_HI_DecodeError, self._reason(str(error)))
            return
        if descriptor != apid("FW_PACKET_FILE"):
            self._warn(self.log_WARNING_HI_InvalidPacketReceived, descriptor)
            return
        try:
            packet = decode(data)
        except FilePacketError as error:
            self._warn(self.log_WARNING_HI_DecodeError, self._reason(str(error)))
            return
        if isinstance(packet, StartPacket):
            self._on_start(packet)
        elif isinstance(packet, DataPacket):
            self._on_data(packet)
        elif isinstance(packet, EndPacket):
            self._on_end(packet)
        else:
            self._on_cancel(packet)

    # ---------------------------------------------------------------- packets
    def _on_start(self, packet: StartPacket) -> None:
        name = self._name(packet.destination)
        if self.mode == RECEIVING:
            self._warn(self.log_WARNING_HI_UplinkInterrupted, self._name(self.transfer.name), name)
            self._abort()
        self.mode = DISCARDING  # until the file is open: its DATA is then dropped quietly
        self._clear_throttles()
        if self.storage_root is None:
            self._warn(self.log_WARNING_HI_FileOpenError, name, "no storage root configured")
            return
        try:
            path = resolve(self.storage_root, packet.destination, self.absolute_paths)
        except PathRejected as error:
            self._warn(self.log_WARNING_HI_DestinationRejected, name, self._reason(str(error)))
            return
        if path.is_dir():
            self._warn(self.log_WARNING_HI_DestinationRejected, name, "names a directory")
            return
        temp = temp_name(path)
        doing = "creating its directory"
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            doing = "creating its temporary file"
            fd = os.open(temp, os.O_RDWR | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW | os.O_CLOEXEC,
                         0o644)
        except OSError as error:
            self._warn(self.log_WARNING_HI_FileOpenError, name, self._os_reason(error, doing))
            return
        try:
            self._reserve(fd, packet.size)
        except OSError as error:
            os.close(fd)
            self._unlink(temp)
            self._warn(self.log_WARNING_HI_FileWriteError, name,
                       self._os_reason(error, f"cannot reserve {packet.size} bytes"))
            return
        self.transfer = _Transfer(packet.destination, path, temp, fd, packet.size, packet.sequence)
        self.transfer.seen.add(packet.sequence)
        self.mode = RECEIVING

    def _on_data(self, packet: DataPacket) -> None:
        if self.mode == DISCARDING:
            return
        if self.mode == IDLE:
            self._warn(self.log_WARNING_HI_PacketWithoutStart, "DATA", packet.sequence)
            return
        t = self.transfer
        if not self._in_sequence(packet.sequence):
            return
        end = packet.offset + len(packet.data)
        if end > t.size:
            self._warn(self.log_WARNING_HI_PacketOutOfBounds, packet.sequence, self._name(t.name),
                       packet.offset, len(packet.data))
            return
        try:
            self._write_at(t.fd, packet.data, packet.offset)
        except OSError as error:
            doing = f"writing {len(packet.data)} bytes at {packet.offset}"
            self._warn(self.log_WARNING_HI_FileWriteError, self._name(t.name),
                       self._os_reason(error, doing))
            self._abort()
            self.mode = DISCARDING
            return
        t.coverage.add(packet.offset, end)

    def _on_end(self, packet: EndPacket) -> None:
        if self.mode == DISCARDING:
            self.mode = IDLE
            return
        if self.mode == IDLE:
            self._warn(self.log_WARNING_HI_PacketWithoutStart, "END", packet.sequence)
            return
        t = self.transfer
        name = self._name(t.name)
        self._in_sequence(packet.sequence)
        self.mode = IDLE
        if t.coverage.total != t.size:
            self._warn(self.log_WARNING_HI_FileSizeMismatch, name, t.size, t.coverage.total)
            self._abort()
            return
        try:
            self._sync(t.fd)
            computed = file_checksum(t.fd, t.size)
        except OSError as error:
            self._warn(self.log_WARNING_HI_FileWriteError, name, self._os_reason(error, "syncing"))
            self._abort()
            return
        if computed != packet.checksum:
            self._warn(self.log_WARNING_HI_BadChecksum, name, computed, packet.checksum)
            self._abort()
            return
        try:
            os.close(t.fd)
            t.fd = -1
            os.replace(t.temp, t.path)
        except OSError as error:
            self._warn(self.log_WARNING_HI_FileWriteError, name,
                       self._os_reason(error, "renaming"))
            self._abort()
            return
        self.transfer = None
        self._sync_directory(t.path.parent)
        self.files_received += 1
        self.log_ACTIVITY_HI_FileReceived(name)
        self.tlmWrite_FilesReceived(self.files_received)

    def _on_cancel(self, packet: CancelPacket) -> None:
        if self.mode == RECEIVING:
            self._warn(self.log_WARNING_LO_UplinkCanceled, self._name(self.transfer.name))
            self._abort()
        elif self.mode == IDLE:
            self._warn(self.log_WARNING_LO_UplinkCanceled, "")
        self.mode = IDLE

    def _in_sequence(self, index: int) -> bool:
        """Checks a packet's sequence index; False for a duplicate (to be dropped)."""
        t = self.transfer
        if index in t.seen:
            self._warn(self.log_WARNING_HI_PacketDuplicate, index)
            return False
        if index != (t.last_index + 1) & 0xFFFFFFFF:
            self._warn(self.log_WARNING_HI_PacketOutOfOrder, index, t.last_index)
        t.seen.add(index)
        t.last_index = index
        return True

    # ------------------------------------------------------------ file system
    # The I/O steps are methods so tests can make them fail as a full disk would.
    def _reserve(self, fd: int, size: int) -> None:
        """Claims the file's space up front, so a full disk fails the START, not DATA 900."""
        if size == 0 or not hasattr(os, "posix_fallocate"):
            return
        try:
            os.posix_fallocate(fd, 0, size)
        except OSError as error:
            if error.errno not in _NO_RESERVE:
                raise

    def _write_at(self, fd: int, data: bytes, offset: int) -> None:
        view = memoryview(data)
        while view:
            written = os.pwrite(fd, view, offset)
            if written <= 0:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            view = view[written:]
            offset += written

    def _sync(self, fd: int) -> None:
        os.fsync(fd)

    def _sync_directory(self, directory: Path) -> None:
        # The rename is durable only once its directory is synced. The file is already
        # complete under its final name, so a failure here is logged, not reported as a
        # failed uplink.
        try:
            fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        except OSError as error:
            log.warning("%s: could not sync directory %s: %s", self.name, directory, error)

    def _abort(self) -> None:
        """Drops the transfer in progress and its temporary file."""
        t = self.transfer
        self.transfer = None
        if t is None:
            return
        if t.fd >= 0:
            try:
                os.close(t.fd)
            except OSError:
                pass
        self._unlink(t.temp)

    @staticmethod
    def _unlink(path: Path) -> None:
        try:
            os.unlink(path)
        except FileNotFoundError:
            pass
        except OSError as error:
            log.warning("could not remove temporary file %s: %s", path, error)

    # ---------------------------------------------------------------- helpers
    def _warn(self, log_event, *args) -> None:
        log_event(*args)
        self.warnings += 1
        self.tlmWrite_Warnings(self.warnings)

    def _clear_throttles(self) -> None:
        # Each file gets the full throttle allowance of its warnings.
        for event in self.SPEC.events.values():
            if event.throttle is not None:
                getattr(self, f"log_{event.severity}_{event.name}_ThrottleClear")()

    def _name(self, text: str) -> str:
        return fit(text, self._name_size)

    def _reason(self, text: str) -> str:
        return fit(text, self._reason_size)

    def _os_reason(self, error: OSError, doing: str = "") -> str:
        what = error.strerror or str(error)
        return self._reason(f"{doing}: {what}" if doing else what)
