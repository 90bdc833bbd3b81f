@ A sequence file passed every check and is ready to run
event CS_SequenceLoaded(
  fileName: string size NameSize @< The sequence file
) severity activity low id 0x00 format "Loaded sequence {}"

@ A sequence was canceled by CS_CANCEL
event CS_SequenceCanceled(
  fileName: string size NameSize @< The sequence file
) severity activity high id 0x01 format "Sequence file {} canceled"

@ The sequence file exists but could not be read (or no storage is configured)
event CS_FileReadError(
  fileName: string size NameSize @< The sequence file
  reason: string size ReasonSize @< Why
) severity warning high id 0x02 format "Error reading sequence file {}: {}"

@ The sequence file's header or size is invalid
event CS_FileInvalid(
  fileName: string size NameSize @< The sequence file
  stage: FileReadStage @< The check that failed
  error: string size ReasonSize @< What is wrong
) severity warning high id 0x03 format "Sequence file {} invalid. Stage: {} Error: {}"

@ A record of the sequence file is invalid
event CS_RecordInvalid(
  fileName: string size NameSize @< The sequence file
  recordNumber: U32 @< The record (from 0)
  error: string size ReasonSize @< What is wrong
) severity warning high id 0x04 format "Sequence file {}: Record {} invalid. Err: {}"

@ The sequence file is larger than the sequencer accepts
event CS_FileSizeError(
  fileName: string size NameSize @< The sequence file
  $size: U32 @< The file's size (bytes)
  limit: U32 @< The largest size accepted (bytes)
) severity warning high id 0x05 format "Sequence file {} too large. Size: {} Limit: {}"

@ The sequence file does not exist
event CS_FileNotFound(
  fileName: string size NameSize @< The sequence file
) severity warning high id 0x06 format "Sequence file {} not found."

@ The CRC stored in the sequence file does not match its contents
event CS_FileCrcFailure(
  fileName: string size NameSize @< The sequence file
  storedCRC: U32 @< The CRC stored in the file
  computedCRC: U32 @< The CRC computed over the file
) severity warning high id 0x07 format "Sequence file {} had invalid CRC. Stored 0x{x}, Computed 0x{x}."

@ A command of the sequence completed successfully
event CS_CommandComplete(
  fileName: string size NameSize @< The sequence file
  recordNumber: U32 @< The record (from 0)
  opCode: FwOpcodeType @< The command's opcode
) severity activity low id 0x08 format "Sequence file {}: Command {} (opcode 0x{x}) complete"

@ A sequence ran to its end
event CS_SequenceComplete(
  fileName: string size NameSize @< The sequence file
) severity activity high id 0x09 format "Sequence file {} complete"

@ A command of the sequence failed; the sequence stopped
event CS_CommandError(
  fileName: string size NameSize @< The sequence file
  recordNumber: U32 @< The record (from 0)
  opCode: FwOpcodeType @< The command's opcode
  response: Fw.CmdResponse @< The command's response
) severity warning high id 0x0A format "Sequence file {}: Command {} (opcode 0x{x}) completed with error {}"

@ A sequencer command is not valid in the sequencer's present state
event CS_InvalidMode(
  reason: string size ReasonSize @< Why the command was refused
) severity warning high id 0x0B format "Invalid mode: {}"

@ The file holds bytes beyond the header's record count
event CS_RecordMismatch(
  fileName: string size NameSize @< The sequence file
  header_records: U32 @< The number of records in the header
  extra_bytes: U32 @< The number of bytes beyond the last record
) severity warning high id 0x0C format "Sequence file {} header records mismatch: {} in header, found {} extra bytes."

@ The sequence's time base is not the clock's (and not TB_DONT_CARE)
event CS_TimeBaseMismatch(
  fileName: string size NameSize @< The sequence file
  time_base: FwTimeBaseStoreType @< The clock's time base
  seq_time_base: FwTimeBaseStoreType @< The sequence's time base
) severity warning high id 0x0D format "Sequence file {}: Current time base doesn't match sequence time: base: {} seq: {}"

@ The sequence's time context is not the clock's (and not 0xFF, don't care)
event CS_TimeContextMismatch(
  fileName: string size NameSize @< The sequence file
  currTimeContext: FwTimeContextStoreType @< The clock's time context
  seqTimeContext: FwTimeContextStoreType @< The sequence's time context
) severity warning high id 0x0E format "Sequence file {}: Current time context doesn't match sequence context: base: {} seq: {}"

@ A sequence requested on seqRunIn was started
event CS_PortSequenceStarted(
  fileName: string size NameSize @< The sequence file
) severity activity high id 0x0F format "Local request for sequence {} started."

@ A command response arrived that no running sequence awaits (a late response after a
@ timeout or cancel, or a response to another command source)
event CS_UnexpectedCompletion(
  opCode: FwOpcodeType @< The reported opcode
  response: Fw.CmdResponse @< The reported response
) severity warning low id 0x10 format "Command complete status received while no sequence awaits it. Opcode: 0x{x} Response: {}"

@ The run mode changed
event CS_ModeSwitched(
  mode: SeqMode @< The new mode
) severity activity high id 0x11 format "Sequencer switched to {} mode"

@ A sequence command came with no sequence running or loaded
event CS_NoSequenceActive severity warning low id 0x12 format "No sequence active."

@ A sequence file passed CS_VALIDATE
event CS_SequenceValid(
  fileName: string size NameSize @< The sequence file
) severity activity high id 0x13 format "Sequence {} is valid."

@ A command of the sequence did not complete in time; the sequence stopped
event CS_SequenceTimeout(
  fileName: string size NameSize @< The sequence file
  recordNumber: U32 @< The record (from 0)
  opCode: FwOpcodeType @< The command's opcode
) severity warning high id 0x14 format "Sequence {} timed out on command {} (opcode 0x{x})"

@ CS_STEP sent the next command of a MANUAL sequence
event CS_CmdStepped(
  fileName: string size NameSize @< The sequence file
  recordNumber: U32 @< The record stepped to (from 0)
) severity activity high id 0x15 format "Sequence {} command {} stepped"

@ CS_START started a sequence loaded in MANUAL mode
event CS_CmdStarted(
  fileName: string size NameSize @< The sequence file
) severity activity high id 0x16 format "Sequence {} started"

@ CS_JOIN_WAIT waits for the running sequence to end
event CS_JoinWaiting(
  fileName: string size NameSize @< The sequence file
) severity activity high id 0x17 format "Start waiting for sequence file {} to complete"

@ A sequence file name was refused: it is not inside the storage root
event CS_PathRejected(
  fileName: string size NameSize @< The name given
  reason: string size ReasonSize @< Why it was refused
) severity warning high id 0x18 format "Sequence file name {} refused: {}"
