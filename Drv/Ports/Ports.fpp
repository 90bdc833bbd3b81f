module Drv {
  @ Carries raw bytes to or from a byte-stream driver
  port ByteData(
    ref data: Fw.Buffer @< The bytes
  )
}
