module Fw {
  @ A string stored in a fixed-size buffer
  type String

  @ Enabled and disabled states
  enum Enabled {
    DISABLED @< Disabled state
    ENABLED @< Enabled state
  }

  @ On and off states
  enum On {
    OFF @< Off state
    ON @< On state
  }

  @ Success or failure
  enum Success {
    FAILURE @< Failure
    SUCCESS @< Success
  }

  @ Wait or do not wait for something
  enum Wait {
    WAIT
    NO_WAIT
  }
}
