# Components that exercise the framework itself (analysed only by Fw's tests).
module FwTest {

  enum Mode: U8 { IDLE = 0, DRIVE = 3, LOCALIZE = 7 } default IDLE

  array Vec3 = [3] F64

  struct Pose {
    position: Vec3
    heading: F32
    mode: Mode
    flags: [2] bool
  }

  port Ping(value: U32)

  @ An active component whose preamble says it started
  active component Starter {
    async input port poke: Ping
    event port logOut
    text event port logTextOut
    time get port timeCaller
    event Started(n: U32) severity activity low format "started {}"
  }

  @ Takes values from a `block` port and passes them on (Fw's tests of blocking sends)
  active component Relay {
    async input port dataIn: Ping block
    guarded input port guardedIn: Ping
    output port dataOut: [2] Ping
  }

  @ The same, dispatched by whoever calls it (a queued component)
  queued component QueuedRelay {
    async input port dataIn: Ping block
    output port dataOut: Ping
  }

  @ A queued component with every kind of input and command
  queued component Kitchen {
    sync input port syncIn: Ping
    guarded input port guardedIn: Ping
    async input port asyncIn: Ping priority 5 drop
    async input port hookIn: Ping hook
    async input port lowIn: Ping priority 1
    output port pingOut: [2] Ping

    internal port work(value: U32) priority 9
    internal port spill(value: U32) hook

    command recv port cmdIn
    command reg port cmdRegOut
    command resp port cmdResponseOut
    event port logOut
    text event port logTextOut
    time get port timeCaller
    telemetry port tlmOut
    param get port prmGetOut
    param set port prmSetOut

    sync command SET_POSE(pose: Pose, name: string size 8)
    async command TYPES(
      a: U8, b: I8, c: U16, d: I16, e: U32, f: I32, g: U64, h: I64,
      i: F32, j: F64, k: bool, l: Mode, m: string
    ) opcode 0x10
    guarded command GUARDED
    async command HOOKED(n: U32) hook

    event PoseSet(pose: Pose, name: string size 8) severity activity high \
      format "pose {} named {}"
    event Hex(value: U32, ratio: F64) severity diagnostic format "0x{x} {.2f}"
    event Noisy(n: U32) severity warning low format "noisy {}" throttle 3
    event Timed(n: U32) severity warning low format "timed {}" throttle 2 every {seconds = 10}

    telemetry Always: U32
    telemetry Changed: U32 update on change
    telemetry PoseTlm: Pose

    param Gain: F32 default 1.5
    param Label: string size 16
    param ModeParam: Mode default Mode.DRIVE
  }
}
