module Drv {
  @ The outcome of handing bytes to a byte-stream driver (F Prime's Drv.SendStatus)
  enum SendStatus {
    SEND_OK @< All the bytes were taken
    SEND_RETRY @< None were taken: no room now; send again after the driver's ready port
    SEND_ERROR @< None were taken and retrying the same call cannot succeed
  }

  @ Hands bytes to a byte-stream driver that may push back
  port ByteStreamSend(
    ref data: Fw.Buffer @< The bytes to transmit
  ) -> SendStatus

  @ A byte-stream driver can take bytes again (after SEND_RETRY)
  port ByteStreamReady

  @ Bytes of a received stream that never arrived
  port ByteStreamLoss(
    offset: U32 @< Stream offset (modulo 2^32) of the first missing byte
    $size: U32 @< Number of missing bytes
  )
}
