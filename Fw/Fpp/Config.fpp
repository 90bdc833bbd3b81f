# Framework configuration: the integer aliases, constants and dictionary
# enums that fpp-to-dict and fprime-gds 4.4 require (F Prime v4 defaults).

@ Command opcode
type FwOpcodeType = U32
@ Telemetry channel id
type FwChanIdType = U32
@ Event id
type FwEventIdType = U32
@ Parameter id
type FwPrmIdType = U32
@ Data product id
type FwDpIdType = U32
@ Data product priority
type FwDpPriorityType = U32
@ Packet descriptor (ComCfg.Apid representation)
type FwPacketDescriptorType = U16
@ Telemetry packet id
type FwTlmPacketizeIdType = U16
@ Sizes in memory
type FwSizeType = U64
@ Signed sizes in memory
type FwSignedSizeType = I64
@ Serialized length prefix of strings and buffers
type FwSizeStoreType = U16
@ Serialized time base
type FwTimeBaseStoreType = U16
@ Serialized time context
type FwTimeContextStoreType = U8
@ Port indices
type FwIndexType = I16
@ Enumeration storage
type FwEnumStoreType = I32
@ Task priorities
type FwTaskPriorityType = U8
@ Queue priorities
type FwQueuePriorityType = U8

@ Default maximum size of a string whose size is not given
constant FW_FIXED_LENGTH_STRING_SIZE = 256

@ Time bases of F Prime time tags
dictionary enum TimeBase: FwTimeBaseStoreType {
  TB_NONE = 0 @< No time base
  TB_PROC_TIME = 1 @< Processor cycle time
  TB_WORKSTATION_TIME = 2 @< Workstation time
  TB_SC_TIME = 3 @< Spacecraft time
  TB_FPGA_TIME = 4 @< FPGA time
  TB_DONT_CARE = 0xFFFF @< Matches any time base (sequences)
} default TB_NONE

module ComCfg {
  @ Packet descriptors; the CCSDS framing uses them as the APID
  dictionary enum Apid: FwPacketDescriptorType {
    FW_PACKET_COMMAND = 0x0000 @< Command packet
    FW_PACKET_TELEM = 0x0001 @< Telemetry packet
    FW_PACKET_LOG = 0x0002 @< Event packet
    FW_PACKET_FILE = 0x0003 @< File packet
    FW_PACKET_PACKETIZED_TLM = 0x0004 @< Packetized telemetry
    FW_PACKET_DP = 0x0005 @< Data product
    FW_PACKET_IDLE = 0x0006 @< Idle packet
    FW_PACKET_HAND = 0x00FE @< Handshake packet (GDS uplink pacing)
    FW_PACKET_UNKNOWN = 0x00FF @< Unknown packet
    SPP_IDLE_PACKET = 0x07FF @< CCSDS space packet idle APID
    INVALID_UNINITIALIZED = 0x0800 @< Not a valid APID
  } default INVALID_UNINITIALIZED

  @ CCSDS spacecraft id (the GDS's default)
  dictionary constant SpacecraftId = 0x0044

  @ Size of every CCSDS TM frame on the downlink
  dictionary constant TmFrameFixedSize = 1024
}

module Fw {
  module DpCfg {
    @ Size of the user data in a data product container header
    constant CONTAINER_USER_DATA_SIZE = 32

    @ Processing applied to a container before it is written
    enum ProcType: U8 {
      PROC_TYPE_ZERO = 0x01
      PROC_TYPE_ONE = 0x02
      PROC_TYPE_TWO = 0x04
    }
  }

  @ Transmission state of a data product
  enum DpState: U8 {
    UNTRANSMITTED
    PARTIAL
    TRANSMITTED
  } default UNTRANSMITTED
}
