module Hbs {

  @ The Helicopter Base Station (HBS), the rover's co-processor. The ground reaches it
  @ through the RCE: commands relayed by the RCE's hub, events and telemetry relayed back.
  deployment topology Hbs {

    instance cmdDisp
    instance eventManager
    instance tlmChan
    instance prmDb
    instance simTime
    instance rateGroupDriver
    instance rateGroup1
    instance rateGroup2
    instance fileUplink
    instance fileDownlink
    instance textLogger
    instance rceHub
    instance rceUart
    instance fpySeq
    instance integrity
    instance locLauncher
    instance fileReceiver
    instance eventFlags

    command connections instance cmdDisp
    event connections instance eventManager
    telemetry connections instance tlmChan
    param connections instance prmDb
    time connections instance simTime
    text event connections instance textLogger

    connections RateGroups {
      rateGroupDriver.CycleOut[0] -> rateGroup1.CycleIn
      rateGroupDriver.CycleOut[1] -> rateGroup2.CycleIn
      # Telemetry at 1 Hz: it shares the 10 KB/s serial line with the images
      rateGroup2.RateGroupMemberOut[0] -> tlmChan.Run
      rateGroup2.RateGroupMemberOut[1] -> eventManager.run
      rateGroup2.RateGroupMemberOut[2] -> rceHub.run
      rateGroup2.RateGroupMemberOut[3] -> rceUart.run
    }

    @ Commands relayed from the RCE go into the dispatcher; its answers go back
    connections RelayedCommands {
      rceHub.cmdOut -> cmdDisp.seqCmdBuff[0]
      cmdDisp.seqCmdStatus[0] -> rceHub.cmdStatusIn
    }

    @ Events, telemetry and files to the RCE; files from it
    connections Hub {
      eventManager.PktSend -> rceHub.packetIn[0]
      tlmChan.PktSend -> rceHub.packetIn[0]
      fileDownlink.comOut -> rceHub.packetIn[1]
      rceHub.credit[0] -> fileDownlink.Run
      rceHub.packetOut[1] -> fileUplink.comIn
      # Each side's file receiver confirms (or refuses) every file to its sender
      rceHub.packetOut[4] -> fileDownlink.confirmIn
      fileUplink.confirmOut -> rceHub.packetIn[4]
    }

    @ The localizer launcher has its inputs and program verified and its results protected
    connections Localizer {
      locLauncher.verify -> integrity.verify
      locLauncher.verifyManifest -> integrity.verifyManifest
      locLauncher.fileReady -> integrity.fileReady
    }

    @ The serial line
    connections Uart {
      rceHub.uartSend -> rceUart.$send
      rceUart.$recv -> rceHub.uartRecv
      rceUart.ready -> rceHub.uartReady
      rceUart.lost -> rceHub.uartLost
    }

    @ The Fpy sequencer: the dispatcher's second command source, telemetry and parameter
    @ reads, its timers at 1 Hz (the resolution of its waits)
    connections FpySequencer {
      fpySeq.cmdOut -> cmdDisp.seqCmdBuff[1]
      cmdDisp.seqCmdStatus[1] -> fpySeq.cmdResponseIn
      fpySeq.getTlmChan -> tlmChan.TlmGet
      fpySeq.getParam -> prmDb.getPrm
      rateGroup2.RateGroupMemberOut[7] -> fpySeq.checkTimers
    }

    @ The HELO end: chunked files (hub port 2) and event flags (hub port 3) with the RCE
    connections Helo {
      rceHub.packetOut[2] -> fileReceiver.fileIn
      fileReceiver.fileOut -> rceHub.packetIn[2]
      rceHub.credit[1] -> fileReceiver.credit
      rceHub.packetOut[3] -> eventFlags.signalIn
      eventFlags.signalOut -> rceHub.packetIn[3]
    }

    @ A received file is protected (MD5 + Reed-Solomon parity) as soon as it is complete
    connections Integrity {
      fileReceiver.fileReady -> integrity.fileReady
    }
  }
}
