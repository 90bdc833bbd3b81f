module Svc {

  @ Writes formatted (text) events to the console through Python's logging module
  passive component PassiveConsoleTextLogger {

    @ Text events (connect every component's text event port here)
    sync input port TextLogger: Fw.LogText

  }

}
