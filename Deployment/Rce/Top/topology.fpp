module Rce {

  @ The rover's main computer (RCE)
  deployment topology Rce {

    instance cmdDisp
    instance eventManager
    instance framer
    instance deframer
    instance router
    instance comDriver

    command connections instance cmdDisp
    event connections instance eventManager

    @ Ground uplink: TCP -> deframer -> router -> command dispatcher
    connections Uplink {
      comDriver.$recv -> deframer.framedIn
      deframer.deframedOut -> router.dataIn
      router.commandOut -> cmdDisp.seqCmdBuff[0]
    }

    @ Ground downlink: events, telemetry and files -> framer -> TCP
    connections Downlink {
      eventManager.PktSend -> framer.comIn[0]
      framer.framedOut -> comDriver.$send
    }
  }
}
