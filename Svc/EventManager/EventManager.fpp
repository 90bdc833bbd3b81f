module Svc {

  @ Receives the events of all components, filters them and sends them as LOG packets
  active component EventManager {

    # ----------------------------------------------------------------------
    # Types
    # ----------------------------------------------------------------------

    @ Severity level for event filtering (as Fw.LogSeverity, but FATAL cannot be filtered)
    enum FilterSeverity: U8 {
      WARNING_HI = 0 @< Filter WARNING_HI events
      WARNING_LO = 1 @< Filter WARNING_LO events
      COMMAND = 2 @< Filter COMMAND events
      ACTIVITY_HI = 3 @< Filter ACTIVITY_HI events
      ACTIVITY_LO = 4 @< Filter ACTIVITY_LO events
      DIAGNOSTIC = 5 @< Filter DIAGNOSTIC events
    }

    @ Enabled and disabled state (F Prime's sense: ENABLED = 0 lets events through)
    enum Enabled: U8 {
      ENABLED = 0 @< Enabled state
      DISABLED = 1 @< Disabled state
    }

    # ----------------------------------------------------------------------
    # General ports
    # ----------------------------------------------------------------------

    @ Event input port: filters in the caller, then queues the event for the thread
    sync input port LogRecv: Fw.Log

    @ Queue of accepted events, drained by the component's thread. A full queue drops the
    @ event and counts it (EventsDropped).
    internal port loqQueue(
      $id: FwEventIdType @< Event id
      timeTag: Fw.Time @< Time tag
      $severity: Fw.LogSeverity @< Severity
      args: Fw.LogBuffer @< Serialized arguments
    ) hook

    @ Packet send port (LOG packets)
    output port PktSend: Fw.Com

    @ FATAL event announce port
    output port FatalAnnounce: Svc.FatalEvent

    @ Rate group input: reports EventsDropped
    async input port run: Svc.Sched drop

    # ----------------------------------------------------------------------
    # Special ports
    # ----------------------------------------------------------------------

    @ Port for receiving commands
    command recv port CmdDisp

    @ Port for sending command registration requests
    command reg port CmdReg

    @ Port for sending command responses
    command resp port CmdStatus

    @ Port for emitting events
    event port Log

    @ Port for emitting text events
    text event port LogText

    @ Port for emitting telemetry
    telemetry port Tlm

    @ Port for getting the time
    time get port Time

    # ----------------------------------------------------------------------
    # Commands
    # ----------------------------------------------------------------------

    @ Set filter for reporting events. Events are not stored in component.
    sync command SET_EVENT_FILTER(
      filterLevel: FilterSeverity @< Filter level
      filterEnabled: Enabled @< Filter state
    ) opcode 0

    @ Filter a particular ID
    sync command SET_ID_FILTER(
      ID: FwEventIdType @< The event id
      idFilterEnabled: Enabled @< ID filter state (ENABLED filters the id out)
    ) opcode 2

    @ Dump the filter states via events
    sync command DUMP_FILTER_STATE opcode 3

    # ----------------------------------------------------------------------
    # Telemetry
    # ----------------------------------------------------------------------

    @ Number of events dropped due to queue full
    telemetry EventsDropped: U32 id 0 update on change

    # ----------------------------------------------------------------------
    # Events
    # ----------------------------------------------------------------------

    @ Dump severity filter state
    event SEVERITY_FILTER_STATE(
      $severity: FilterSeverity @< The severity level
      enabled: bool @< True if events of that severity are reported
    ) severity activity low id 0 format "{} filter state. {}"

    @ Indicate ID is filtered
    event ID_FILTER_ENABLED(
      ID: FwEventIdType @< The ID filtered
    ) severity activity high id 1 format "ID {} is filtered."

    @ Attempted to add ID to full ID filter ID
    event ID_FILTER_LIST_FULL(
      ID: FwEventIdType @< The ID filtered
    ) severity warning low id 2 format "ID filter list is full. Cannot filter {} ."

    @ Removed an ID from the filter
    event ID_FILTER_REMOVED(
      ID: FwEventIdType @< The ID removed
    ) severity activity high id 3 format "ID filter ID {} removed."

    @ ID not in filter
    event ID_FILTER_NOT_FOUND(
      ID: FwEventIdType @< The ID removed
    ) severity warning low id 4 format "ID filter ID {} not found."

  }

}
