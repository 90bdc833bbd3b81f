"""Drv.SimUart: one end of a simulated serial link (RCE <-> HBS) in virtual time.

Transmit: `send` puts bytes in a bounded transmit buffer (all or nothing: SEND_RETRY
when they do not fit, and `ready` once they would). Whenever the line is idle the UART
takes up to `max_frame_payload` bytes from the buffer, frames them (`wire.py`: stream
offset, length, header CRC-16, CRC-32) and hands the frame to its `SerialLink` wire.
Receive: the wire's bytes go through a resynchronising deframer; good payloads leave on
`recv` in stream order; bad frames and stray bytes are counted and reported, never
delivered; a jump in the stream offset is reported on `lost`, as an event and as
telemetry, so the layer above (file transfer with checksums and retries) knows.
The counters go down as telemetry from `run` (a rate group), not per frame.
"""
from __future__ import annotations

from Fw.component import BUSY, UNTIL_INPUT, component_base
from Utils.Framing.problems import Problem, ProblemReason

from Drv.SimUart.wire import MAX_PAYLOAD, OFFSET_MODULUS, Chunk, UartDeframer, encode_frame

SimUartComponentBase = component_base("Drv.SimUart")

SEND_OK, SEND_RETRY, SEND_ERROR = "SEND_OK", "SEND_RETRY", "SEND_ERROR"

DEFAULT_TX_BUFFER_SIZE = 4096
DEFAULT_MAX_FRAME_PAYLOAD = 512
_U32_MAX = 0xFFFFFFFF
# Frames rejected for these reasons had a recognisable header: they count as corrupted.
_CORRUPT_REASONS = (ProblemReason.CRC_ERROR, ProblemReason.BAD_LENGTH)


class SimUart(SimUartComponentBase):
    def __init__(self, name: str, base_id: int = 0, queue_depth: int | None = None):
        super().__init__(name, base_id, queue_depth)
        self.tx_buffer_size = DEFAULT_TX_BUFFER_SIZE
        self.max_frame_payload = DEFAULT_MAX_FRAME_PAYLOAD
        self.link = None
        self._tx = None                     # the Wire this UART transmits on
        self._tx_buffer = bytearray()
        self._tx_offset = 0                 # stream offset of the next payload byte to frame
        self._tx_started = False            # the START flag goes on the first frame only
        self._retry_size: int | None = None  # size of the refused write awaiting `ready`
        self._deframer = UartDeframer(on_problem=self._problem)
        self._rx_expected = 0               # stream offset of the next byte we expect
        self.carrier = True
        # Counters behind the telemetry channels.
        self.bytes_sent = 0
        self.frames_sent = 0
        self.bytes_received = 0
        self.frames_received = 0
        self.frames_corrupted = 0
        self.bytes_lost = 0
        self.send_retries = 0
        self.tx_high_water = 0
        self._reported = self._counters()   # what the channels hold (nothing written yet)

    # ---------------------------------------------------------------- configure
    def configure(self, **kw) -> bool:
        """tx_buffer_size (bytes), max_frame_payload (1..4095). Bad values are refused with
        a ConfigurationRejected event and the old value kept; returns True if all applied."""
        ok = True
        for key, value in kw.items():
            reason = self._configure_one(key, value)
            if reason is not None:
                ok = False
                self.log_WARNING_HI_ConfigurationRejected(reason[:128])
        return ok

    def _configure_one(self, key: str, value) -> str | None:
        if key not in ("tx_buffer_size", "max_frame_payload"):
            return f"unknown setting {key!r}"
        if isinstance(value, bool) or not isinstance(value, int):
            return f"{key} must be an integer, got {value!r}"
        if key == "max_frame_payload":
            if not 1 <= value <= MAX_PAYLOAD:
                return f"max_frame_payload {value} is outside 1..{MAX_PAYLOAD}"
            self.max_frame_payload = value
            return None
        if not 1 <= value <= _U32_MAX:
            return f"tx_buffer_size {value} is outside 1..{_U32_MAX}"
        if value < len(self._tx_buffer):
            return f"tx_buffer_size {value} is below the {len(self._tx_buffer)} bytes buffered"
        self.tx_buffer_size = value
        return None

    # ------------------------------------------------------------- link side
    def link_attached(self, tx, link) -> None:
        """Called by SerialLink.attach: `tx` is the wire this UART transmits on."""
        self.link = link
        self._tx = tx
        self.carrier = not link.is_cut
        self._kick()
        self.idle_changed()

    def carrier_changed(self, up: bool) -> None:
        """Called by the link (carrier detect) when the cable is cut or restored."""
        if up == self.carrier:
            return
        self.carrier = up
        # A frame interrupted by the cut can never complete; forget it now rather than
        # letting it wait for bytes (it is reported as truncated).
        self._deframer.reset()
        self.idle_changed()
        if up:
            self.log_ACTIVITY_HI_LinkRestored()
        else:
            self.log_WARNING_HI_LinkCut()

    def wire_in(self, data: bytes) -> None:
        """Bytes that crossed the wire (possibly damaged)."""
        chunks: list[Chunk] = self._deframer.feed(data)
        for chunk in chunks:
            self._accept(chunk)
        self.idle_changed()   # the link calls this, not a port: the rate group must look again

    # -------------------------------------------------------------- receiving
    def _accept(self, chunk: Chunk) -> None:
        self.frames_received += 1
        if chunk.start:
            # The peer's transmitter (re)started: its stream begins here, nothing is missing,
            # but what came before (an unfinished message of the old stream) cannot go on.
            if self.frames_received > 1 or chunk.offset != 0:
                self.log_ACTIVITY_LO_PeerStarted(chunk.offset)
                self._discontinuity(chunk.offset, 0)
        else:
            gap = (chunk.offset - self._rx_expected) % OFFSET_MODULUS
            if gap:
                self._report_loss(self._rx_expected, chunk.offset, gap)
        self._rx_expected = (chunk.offset + len(chunk.payload)) % OFFSET_MODULUS
        self.bytes_received += len(chunk.payload)
        if self.isConnected_recv_OutputPort(0):
            self.recv_out(0, chunk.payload)

    def _report_loss(self, expected: int, got: int, gap: int) -> None:
        if gap >= OFFSET_MODULUS // 2:
            # The offset went backwards: not a loss we can size (e.g. a peer that restarted
            # without its START frame reaching us). Report it and follow the new stream.
            self.log_WARNING_LO_FrameDropped(
                "out_of_sequence", f"frame at offset {got}, expected {expected}"[:128])
            self._discontinuity(got, 0)
            return
        self.bytes_lost += gap
        self.log_WARNING_HI_DataLost(expected, gap)
        self._discontinuity(expected, gap)

    def _discontinuity(self, offset: int, size: int) -> None:
        """Tells the layer above the received stream jumped (size 0: by an unknown amount)."""
        if self.isConnected_lost_OutputPort(0):
            self.lost_out(0, offset, size)

    def _problem(self, problem: Problem) -> None:
        if problem.reason in _CORRUPT_REASONS:
            self.frames_corrupted += 1
        self.log_WARNING_LO_FrameDropped(str(problem.reason)[:32], problem.detail[:128])

    # --------------------------------------------------------------- telemetry
    def _counters(self) -> tuple:
        return (self.bytes_sent, self.bytes_received, self.frames_sent, self.frames_received,
                self.frames_corrupted, self.bytes_dropped, self.bytes_lost, self.send_retries,
                self.tx_high_water)

    def run_handler(self, portNum: int, context: int) -> None:
        counters = self._counters()
        if counters == self._reported:
            return   # the channels are "update on change": writing them again sends nothing
        (bytes_sent, bytes_received, frames_sent, frames_received, frames_corrupted,
         bytes_dropped, bytes_lost, send_retries, tx_high_water) = counters
        self.tlmWrite_BytesSent(bytes_sent)
        self.tlmWrite_BytesReceived(bytes_received)
        self.tlmWrite_FramesSent(frames_sent)
        self.tlmWrite_FramesReceived(frames_received)
        self.tlmWrite_FramesCorrupted(frames_corrupted)
        self.tlmWrite_BytesDropped(bytes_dropped)
        self.tlmWrite_BytesLost(bytes_lost)
        self.tlmWrite_SendRetries(send_retries)
        self.tlmWrite_TxBufferHighWater(tx_high_water)
        self._reported = counters

    def idle_until(self, port: str) -> float:
        """run has nothing to write until a counter changes."""
        return BUSY if self._counters() != self._reported else UNTIL_INPUT

    @property
    def bytes_dropped(self) -> int:
        return self._deframer.stats.bytes_discarded

    # ------------------------------------------------------------- transmitting
    @property
    def tx_free(self) -> int:
        return self.tx_buffer_size - len(self._tx_buffer)

    @property
    def tx_buffered(self) -> int:
        return len(self._tx_buffer)

    def send_handler(self, portNum: int, data: bytes) -> str:
        if not isinstance(data, (bytes, bytearray, memoryview)):
            # bytes(5) would quietly make five zero bytes: refuse anything that is not a buffer.
            self.log_WARNING_LO_SendRejected(0, f"not a byte buffer: {type(data).__name__}")
            return SEND_ERROR
        data = bytes(data)
        if not data:
            return SEND_OK
        if self._tx is None:
            self.log_WARNING_LO_SendRejected(len(data), "not attached to a serial link")
            return SEND_ERROR
        if len(data) > self.tx_buffer_size:
            self.log_WARNING_LO_SendRejected(
                len(data), f"larger than the {self.tx_buffer_size}-byte transmit buffer")
            return SEND_ERROR
        if len(data) > self.tx_free:
            # All or nothing, so the caller never has to work out what was taken.
            self._retry_size = max(self._retry_size or 0, len(data))
            self.send_retries += 1
            return SEND_RETRY
        self._tx_buffer += data
        if len(self._tx_buffer) > self.tx_high_water:
            self.tx_high_water = len(self._tx_buffer)
        self._kick()
        return SEND_OK

    def _kick(self) -> None:
        """Puts the next frame on the line if the line is idle and bytes are waiting."""
        if self._tx is None or self._tx.busy or not self._tx_buffer:
            return
        size = min(self.max_frame_payload, len(self._tx_buffer))
        payload = bytes(self._tx_buffer[:size])
        del self._tx_buffer[:size]
        frame = encode_frame(self._tx_offset, payload, start=not self._tx_started)
        self._tx_started = True
        self._tx_offset = (self._tx_offset + size) % OFFSET_MODULUS
        self.bytes_sent += size
        self.frames_sent += 1
        self._tx.transmit(frame, self._transmitted)

    def _transmitted(self) -> None:
        """The wire finished a frame: start the next, then tell a waiting sender."""
        self._kick()
        self.idle_changed()   # called by the wire, not a port
        # min(): a buffer shrunk by configure() must still wake the sender once it empties.
        if self._retry_size is not None and \
                self.tx_free >= min(self._retry_size, self.tx_buffer_size):
            self._retry_size = None
            if self.isConnected_ready_OutputPort(0):
                self.ready_out(0)
