module Svc {
  @ Frames F Prime packets for the ground link (CCSDS TM frames or the fprime framing)
  passive component Framer {

    @ Packets to downlink (events, telemetry, files)
    guarded input port comIn: [FramerComPorts] Fw.Com

    @ Framed bytes for the link driver
    output port framedOut: Drv.ByteData

    event port Log
    text event port LogText
    time get port Time
    telemetry port Tlm

    @ A packet could not be framed
    event PacketNotFramed(
      $size: U32 @< Packet size
      reason: string size 128 @< Why
    ) severity warning high id 0 format "Packet of {} bytes not framed: {}" throttle 10

    @ Packets framed
    telemetry PacketsFramed: U32 id 0

    @ Bytes sent to the link driver
    telemetry BytesFramed: U64 id 1
  }
}
