module Rce {
  deployment topology Rce {
    instance cmdDisp
    command connections instance cmdDisp
  }
}
