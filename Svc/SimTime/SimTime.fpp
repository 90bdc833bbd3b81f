module Svc {

  @ The time source of a simulated deployment: the scheduler's clock as F Prime time tags
  passive component SimTime {

    @ Returns the current time (connect every component's time get port here)
    sync input port timeGetPort: Fw.Time

  }

}
