"""python -m Deployment.Rce -a 127.0.0.1 -p 50050: the rover's main computer (RCE)."""
import sys

from Fw.launch import main

sys.exit(main("Rce"))
