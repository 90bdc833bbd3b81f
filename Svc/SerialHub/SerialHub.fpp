module Svc {
  @ Joins two deployments over a byte link (F Prime's hub pattern): relays commands from this
  @ side's dispatcher to the other deployment and carries packets (events, telemetry, files)
  @ both ways.
  passive component SerialHub {

    # ----------------------------------------------------------------------
    # Ports
    # ----------------------------------------------------------------------

    @ Packets to send to the other deployment: [0] events and telemetry, [1] file packets,
    @ [2] HELO file transfers, [3] HELO signals, [4] file confirmations
    guarded input port packetIn: [SerialHubPacketPorts] Fw.Com

    @ Packets received from the other deployment, by kind: [0] events and telemetry, [1] files,
    @ [2] HELO file transfers, [3] HELO signals, [4] file confirmations
    output port packetOut: [SerialHubPacketPorts] Fw.Com

    @ Commands relayed from the other deployment, into the local dispatcher (seqCmdBuff)
    output port cmdOut: Fw.Com

    @ Responses of the local dispatcher to relayed commands (seqCmdStatus)
    sync input port cmdStatusIn: Fw.CmdResponse

    @ Bytes to the link driver
    output port uartSend: Drv.ByteStreamSend

    @ Bytes from the link driver
    sync input port uartRecv: Drv.ByteData

    @ The link driver can take bytes again
    sync input port uartReady: Drv.ByteStreamReady

    @ The link driver lost received bytes
    sync input port uartLost: Drv.ByteStreamLoss

    @ Ages relayed commands (timeouts), offers credit, writes the message counters
    sync input port run: Svc.Sched

    @ Invoked while the backlog is under its low-water mark: a producer driven by it (a file
    @ sender's Run port) is paced by the line itself, never outrunning it. Every connected
    @ port is invoked: [0] the file packet sender, [1] the HELO chunk sender
    output port credit: [SerialHubCreditPorts] Svc.Sched

    @ Commands for the other deployment arrive here (the hub registers their opcodes)
    command recv port cmdIn
    command reg port cmdRegOut
    command resp port cmdResponseOut
    event port Log
    text event port LogText
    time get port Time
    telemetry port Tlm

    # ----------------------------------------------------------------------
    # Events
    # ----------------------------------------------------------------------

    @ A relayed command got no response in time, counted from when the link driver took it
    event RemoteCommandTimeout(
      $opcode: FwOpcodeType @< The opcode
      timeout: U32 @< Seconds waited
    ) severity warning high id 0 format "Relayed command 0x{x} got no response in {} s"

    @ A message from the link could not be decoded
    event MessageDropped(
      reason: string size 128 @< Why
    ) severity warning low id 1 format "Hub dropped a link message: {}" throttle 10

    @ The transmit backlog is full: a message was dropped
    event BacklogOverflow(
      $size: U32 @< Bytes of the dropped message
      backlog: U32 @< Bytes waiting
    ) severity warning high id 2 format "Hub backlog full: dropped a {}-byte message ({} bytes waiting)" throttle 10

    @ The link lost bytes of the received stream
    event LinkDataLost(
      $size: U32 @< Bytes lost
    ) severity warning high id 3 format "Hub: the link lost {} received bytes" throttle 10

    @ The link driver refused bytes for good
    event SendError(
      $size: U32 @< Bytes refused
    ) severity warning high id 4 format "Hub: the link driver refused a {}-byte message" throttle 10

    @ A relayed command still waited for the line when its time was up: it was taken back
    @ and never sent, so it cannot execute later
    event RemoteCommandWithdrawn(
      $opcode: FwOpcodeType @< The opcode
      timeout: U32 @< Seconds it waited
    ) severity warning high id 5 format "Relayed command 0x{x} withdrawn unsent after waiting {} s for the line"

    # ----------------------------------------------------------------------
    # Telemetry
    # ----------------------------------------------------------------------

    @ Messages sent over the link
    telemetry MessagesSent: U32 id 0 update on change

    @ Messages received over the link
    telemetry MessagesReceived: U32 id 1 update on change

    @ Bytes waiting for the link
    telemetry Backlog: U32 id 2 update on change

    @ Commands relayed to the other deployment
    telemetry CommandsRelayed: U32 id 3 update on change
  }
}
