"""python -m Deployment.Sim -a 127.0.0.1 -p 50000: RCE + HBS + serial line, paced to the wall
clock, the RCE linked to the GDS (what build-artifacts/Sim/bin/Sim runs)."""
import sys

from Fw.launch import main

sys.exit(main("Sim"))
