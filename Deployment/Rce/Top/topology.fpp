module Rce {

  @ The rover's main computer (RCE)
  deployment topology Rce {

    instance cmdDisp
    instance eventManager
    instance tlmChan
    instance prmDb
    instance simTime
    instance rateGroupDriver
    instance rateGroup1
    instance rateGroup2
    instance framer
    instance deframer
    instance router
    instance comDriver
    instance fileUplink
    instance fileDownlink
    instance textLogger
    instance cmdSeq
    instance hbsHub
    instance hbsUart
    instance hbsFileSend
    instance hbsFileReceive
    instance fpySeq
    instance mobility
    instance heloManager
    instance navCam

    command connections instance cmdDisp
    event connections instance eventManager
    telemetry connections instance tlmChan
    param connections instance prmDb
    time connections instance simTime
    text event connections instance textLogger

    @ The base tick drives the 10 Hz and 1 Hz rate groups
    connections RateGroups {
      rateGroupDriver.CycleOut[0] -> rateGroup1.CycleIn
      rateGroupDriver.CycleOut[1] -> rateGroup2.CycleIn
      rateGroup1.RateGroupMemberOut[0] -> fileDownlink.Run
      rateGroup2.RateGroupMemberOut[0] -> tlmChan.Run
      rateGroup2.RateGroupMemberOut[1] -> eventManager.run
      rateGroup2.RateGroupMemberOut[2] -> hbsHub.run
      rateGroup2.RateGroupMemberOut[3] -> hbsUart.run
    }

    @ The sequencer sends its commands through the dispatcher's second command source
    connections Sequencer {
      cmdSeq.comCmdOut -> cmdDisp.seqCmdBuff[1]
      cmdDisp.seqCmdStatus[1] -> cmdSeq.cmdResponseIn
    }

    @ Ground uplink: TCP -> deframer -> router -> command dispatcher / file uplink
    connections Uplink {
      comDriver.$recv -> deframer.framedIn
      comDriver.ready -> deframer.linkReady
      deframer.deframedOut -> router.dataIn
      router.commandOut -> cmdDisp.seqCmdBuff[0]
      cmdDisp.seqCmdStatus[0] -> router.cmdResponseIn
      router.fileOut -> fileUplink.comIn
    }

    @ Ground downlink: events, telemetry and files -> framer -> TCP
    connections Downlink {
      eventManager.PktSend -> framer.comIn[0]
      tlmChan.PktSend -> framer.comIn[1]
      fileDownlink.comOut -> framer.comIn[2]
      hbsHub.packetOut[0] -> framer.comIn[3]
      framer.framedOut -> comDriver.$send
    }

    @ The HBS: files both ways through the hub, over the serial line
    connections Hbs {
      hbsFileSend.comOut -> hbsHub.packetIn[1]
      hbsHub.credit[0] -> hbsFileSend.Run
      hbsHub.packetOut[1] -> hbsFileReceive.comIn
      # Each side's file receiver confirms (or refuses) every file to its sender
      hbsHub.packetOut[4] -> hbsFileSend.confirmIn
      hbsFileReceive.confirmOut -> hbsHub.packetIn[4]
      hbsHub.uartSend -> hbsUart.$send
      hbsUart.$recv -> hbsHub.uartRecv
      hbsUart.ready -> hbsHub.uartReady
      hbsUart.lost -> hbsHub.uartLost
    }

    @ The Fpy sequencer: the dispatcher's third command source, telemetry and parameter reads,
    @ its timers at 10 Hz (the resolution of its waits)
    connections FpySequencer {
      fpySeq.cmdOut -> cmdDisp.seqCmdBuff[2]
      cmdDisp.seqCmdStatus[2] -> fpySeq.cmdResponseIn
      fpySeq.getTlmChan -> tlmChan.TlmGet
      fpySeq.getParam -> prmDb.getPrm
      rateGroup1.RateGroupMemberOut[1] -> fpySeq.checkTimers
    }

    @ The HELO commands: chunked files (hub port 2) and signals (hub port 3) with the HBS
    connections Helo {
      heloManager.fileOut -> hbsHub.packetIn[2]
      hbsHub.packetOut[2] -> heloManager.fileIn
      heloManager.signalOut -> hbsHub.packetIn[3]
      hbsHub.packetOut[3] -> heloManager.signalIn
      hbsHub.credit[1] -> heloManager.credit
    }

    @ The NavCam announces each panorama it stored: mobility's image source
    connections NavCam {
      navCam.panoramaOut -> mobility.panoramaIn
    }
  }
}
