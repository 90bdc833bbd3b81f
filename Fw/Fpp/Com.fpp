module Fw {
  @ A packet of bytes (an F Prime packet or framed bytes)
  type ComBuffer

  @ Carries a packet
  port Com(
    ref data: ComBuffer @< The packet
    context: U32 @< Context (the sender's port or sequence)
  )

  @ Carries a buffer of bytes
  type Buffer

  @ Sends a buffer of bytes
  port BufferSend(
    ref fwBuffer: Fw.Buffer @< The buffer
  )
}
