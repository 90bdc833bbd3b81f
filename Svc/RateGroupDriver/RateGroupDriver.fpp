module Svc {

  @ Divides a base tick from the scheduler into the cycles of several rate groups
  passive component RateGroupDriver {

    @ Base tick input, for driving the divider from outside instead of the scheduler
    sync input port CycleIn: Svc.Sched

    @ Cycle outputs, one per rate group; the context is the base tick count
    output port CycleOut: [RateGroupDriverRateGroupPorts] Svc.Sched

  }

}
