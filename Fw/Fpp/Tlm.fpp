module Fw {
  @ Serialized telemetry value
  type TlmBuffer

  @ Writes a telemetry channel value
  port Tlm(
    $id: FwChanIdType @< Channel id
    ref timeTag: Fw.Time @< Time tag
    ref val: TlmBuffer @< Serialized value
  )
}
