"""A live ground session: builds, starts fprime-gds on loopback, which starts the deployment.

    python -m Ground.gds Rce                 # headless GDS + the Rce deployment
    python -m Ground.gds Rce --gui html      # with the GDS web UI (http://127.0.0.1:<port>)
    python -m Ground.gds Rce --framing fprime --acceleration 10

The GDS launches build-artifacts/Rce/bin/Rce (F Prime's build-artifacts
convention); Ctrl-C ends the session. It prints how to point fprime-cli at it.
"""
from __future__ import annotations

import argparse
import signal
import sys
import time
from datetime import datetime
from pathlib import Path

from Fw.settings import SettingsError, load_settings
from Ground.build import BuildError
from Ground.session import GdsSession


def main(argv: list[str] | None = None) -> int:
    try:
        settings = load_settings()
    except SettingsError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    parser = argparse.ArgumentParser(prog="python -m Ground.gds", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("deployment", nargs="?", default=settings.get("project", "deployments")[0])
    parser.add_argument("--gui", choices=("none", "html"), default=settings.get("gds", "gui"))
    parser.add_argument("--framing", choices=("space-packet-space-data-link", "fprime"),
                        default=settings.get("gds", "framing"))
    parser.add_argument("--port", type=int, default=settings.get("gds", "port"),
                        help="TCP port of the GDS's flight link (loopback)")
    parser.add_argument("--gui-port", type=int, default=5000)
    parser.add_argument("--acceleration", type=float, default=settings.get("runtime", "acceleration"))
    parser.add_argument("--logs", type=Path, default=settings.path_of("storage", "gds_logs"))
    parser.add_argument("--duration", type=float, default=None,
                        help="end the session after this many wall seconds (default: until Ctrl-C)")
    args = parser.parse_args(argv)
    if args.acceleration <= 0:
        parser.error("--acceleration must be positive")
    workdir = args.logs / f"{args.deployment}-{datetime.now():%Y%m%dT%H%M%S}"
    session = GdsSession(args.deployment, workdir=workdir, framing=args.framing, port=args.port,
                         gui=args.gui, gui_port=args.gui_port if args.gui == "html" else None,
                         acceleration=args.acceleration)
    try:
        session.start()
    except (BuildError, RuntimeError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    print(f"GDS running on 127.0.0.1:{session.port} ({args.framing}), deployment {args.deployment}")
    print(f"session files: {workdir}")
    if args.gui == "html":
        print(f"web UI: http://127.0.0.1:{session.gui_port}/")
    print("point fprime-cli at it:\n  " + session.cli_hint().replace("\n", "\n  "))
    print("Ctrl-C to stop.")
    stopping = []
    signal.signal(signal.SIGTERM, lambda *a: stopping.append(1))
    deadline = None if args.duration is None else time.monotonic() + args.duration
    try:
        while not stopping and session.gds.poll() is None:
            if deadline is not None and time.monotonic() > deadline:
                break
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        session.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
