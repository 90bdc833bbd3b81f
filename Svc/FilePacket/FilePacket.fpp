module Svc {
  @ The kind of an F Prime file packet: the U8 after the packet descriptor
  enum FilePacketType: U8 {
    START = 0 @< Opens a transfer: file size, source and destination names
    DATA = 1 @< A chunk of the file at a byte offset
    END = 2 @< Closes a transfer with the CFDP checksum of the file
    CANCEL = 3 @< Abandons the transfer in progress
  }

  @ Largest file name of file transfer events and commands (bytes); a START packet
  @ carries each name behind a U8 length, so no longer name can be sent
  constant FileTransferNameSize = 255

  @ Largest reason text of a file transfer warning (bytes)
  constant FileTransferReasonSize = 128
}
