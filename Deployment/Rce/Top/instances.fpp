module Rce {

  # Each instance has its own block of 0x100 ids.

  instance cmdDisp: Svc.CmdDispatcher base id 0x0100 queue size 64

  instance eventManager: Svc.EventManager base id 0x0200 queue size 128

  instance framer: Svc.Framer base id 0x0900

  instance deframer: Svc.Deframer base id 0x0A00

  instance router: Svc.FprimeRouter base id 0x0B00

  instance comDriver: Drv.TcpClient base id 0x0C00
}
