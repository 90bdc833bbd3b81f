module Rce {
  instance cmdDisp: Svc.CmdDispatcher base id 0x0100 queue size 64
}
