module Svc {
  @ Announces a FATAL event (to a fatal handler)
  port FatalEvent(
    Id: FwEventIdType @< The id of the FATAL event
  )
}
