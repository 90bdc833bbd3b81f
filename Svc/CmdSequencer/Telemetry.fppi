@ Sequences loaded (by CS_RUN or seqRunIn)
telemetry CS_LoadCommands: U32 id 0x00

@ Sequences canceled (by CS_CANCEL)
telemetry CS_CancelCommands: U32 id 0x01

@ Errors: bad files, refused names, failed or timed-out commands
telemetry CS_Errors: U32 id 0x02

@ Commands that completed successfully, over all sequences
telemetry CS_CommandsExecuted: U32 id 0x03

@ Sequences that ran to their end
telemetry CS_SequencesCompleted: U32 id 0x04
