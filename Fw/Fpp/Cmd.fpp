module Fw {
  @ Serialized command arguments
  type CmdArgBuffer

  @ Registers an opcode with the command dispatcher
  port CmdReg(
    opCode: FwOpcodeType @< Command opcode
  )

  @ Sends a command to a component
  port Cmd(
    opCode: FwOpcodeType @< Command opcode
    cmdSeq: U32 @< Command sequence number
    ref args: CmdArgBuffer @< Serialized arguments
  )

  @ The outcome of a command
  enum CmdResponse {
    OK = 0 @< Command successfully executed
    INVALID_OPCODE = 1 @< Invalid opcode dispatched
    VALIDATION_ERROR = 2 @< Command failed validation
    FORMAT_ERROR = 3 @< Command failed to deserialize
    EXECUTION_ERROR = 4 @< Command had an execution error
    BUSY = 5 @< Component busy
  }

  @ Reports the outcome of a command
  port CmdResponse(
    opCode: FwOpcodeType @< Command opcode
    cmdSeq: U32 @< Command sequence number
    response: CmdResponse @< The outcome
  )
}
