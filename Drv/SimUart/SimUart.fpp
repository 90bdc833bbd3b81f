module Drv {
  @ A simulated UART: framed, CRC-checked bytes over a SerialLink in virtual time
  passive component SimUart {

    # ----------------------------------------------------------------------
    # Ports
    # ----------------------------------------------------------------------

    @ Bytes to transmit; SEND_RETRY when the transmit buffer has no room for all of them
    sync input port $send: Drv.ByteStreamSend

    @ Received payload bytes whose frame checked good, in stream order
    output port $recv: Drv.ByteData

    @ The transmit buffer has room again for the write that got SEND_RETRY
    output port ready: Drv.ByteStreamReady

    @ The received stream jumped, reported before the next good chunk: bytes were lost (size
    @ > 0), or the peer's stream restarted or went backwards (size 0)
    output port lost: Drv.ByteStreamLoss

    @ Writes the counters' telemetry, at the rate group's pace (as F Prime's LinuxUartDriver
    @ does from its run port): per frame it would cost more than the frame itself
    sync input port run: Svc.Sched

    event port Log
    text event port LogText
    time get port Time
    telemetry port Tlm

    # ----------------------------------------------------------------------
    # Events
    # ----------------------------------------------------------------------

    @ Received bytes were thrown away: a frame with a bad checksum or length, or bytes outside frames
    event FrameDropped(
      reason: string size 32 @< The kind of problem (crc_error, bad_length, garbage, truncated)
      detail: string size 128 @< What was seen
    ) severity warning low id 0 format "UART frame dropped ({}): {}" \
      throttle 10 every {seconds = 60}

    @ The received stream skipped bytes: frames were lost or dropped on the way
    event DataLost(
      offset: U32 @< Stream offset of the first missing byte
      $size: U32 @< Missing bytes
    ) severity warning high id 1 format "UART lost {} bytes of the received stream at offset {}" \
      throttle 10 every {seconds = 60}

    @ The carrier went away: the link is cut, bytes sent now are lost
    event LinkCut severity warning high id 2 format "UART link cut (carrier lost)"

    @ The carrier came back
    event LinkRestored severity activity high id 3 format "UART link restored (carrier back)"

    @ A write was refused and cannot succeed if repeated
    event SendRejected(
      $size: U32 @< Bytes offered
      reason: string size 128 @< Why
    ) severity warning low id 4 format "UART refused a {}-byte write: {}" throttle 10

    @ A configuration value was refused; the previous value stays
    event ConfigurationRejected(
      reason: string size 128 @< Why
    ) severity warning high id 5 format "UART configuration rejected: {}"

    @ The peer's transmitter (re)started its stream
    event PeerStarted(
      offset: U32 @< Stream offset of its first frame
    ) severity activity low id 6 format "UART peer stream started at offset {}"

    # ----------------------------------------------------------------------
    # Telemetry
    # ----------------------------------------------------------------------

    @ Payload bytes put on the wire
    telemetry BytesSent: U64 id 0 update on change

    @ Payload bytes delivered on recv
    telemetry BytesReceived: U64 id 1 update on change

    @ Frames put on the wire
    telemetry FramesSent: U32 id 2 update on change

    @ Good frames received
    telemetry FramesReceived: U32 id 3 update on change

    @ Frames whose header or payload checksum, or length, was wrong
    telemetry FramesCorrupted: U32 id 4 update on change

    @ Received wire bytes thrown away (bad frames, bytes outside frames)
    telemetry BytesDropped: U64 id 5 update on change

    @ Received-stream payload bytes known missing (sequence gaps)
    telemetry BytesLost: U64 id 6 update on change

    @ Writes answered SEND_RETRY
    telemetry SendRetries: U32 id 7 update on change

    @ Most bytes ever waiting in the transmit buffer
    telemetry TxBufferHighWater: U32 id 8 update on change
  }
}
