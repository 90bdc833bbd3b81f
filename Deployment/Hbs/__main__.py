"""python -m Deployment.Hbs: the HBS alone has no ground link; run it with the RCE in the
whole-system simulation (python -m Deployment.Sim, or python -m Ground.gds Sim)."""
import sys

print("The HBS is reached through the RCE: run `python -m Ground.gds Sim` "
      "(or `python -m Deployment.Sim`).", file=sys.stderr)
sys.exit(2)
