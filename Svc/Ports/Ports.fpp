module Svc {
  @ Rate group tick
  port Sched(
    context: U32 @< The cycle context
  )
}
