"""Starts a deployment as its own process, paced to the wall clock.

This is what build-artifacts/<Deployment>/bin/<Deployment> runs; the GDS
starts it as `<exe> -p PORT -a ADDR`, as it does a C++ F Prime deployment.
"""
from __future__ import annotations

import argparse
import logging
import signal
import sys
from pathlib import Path

from Fw.runtime import Runtime
from Fw.settings import SettingsError, load_settings
from Fw.topology import Deployment, optional_module


def composition(name: str):
    """The System class of Deployment/<name>/system.py, or None for an FPP deployment."""
    module = optional_module(f"Deployment.{name}.system")
    return None if module is None else module.System


def parse_args(name: str, argv: list[str] | None):
    parser = argparse.ArgumentParser(prog=name, description=f"The {name} deployment.")
    parser.add_argument("-a", "--address", help="GDS address (loopback only)")
    parser.add_argument("-p", "--port", type=int, help="GDS TCP port")
    parser.add_argument("--framing", help="space-packet-space-data-link or fprime")
    parser.add_argument("--acceleration", type=float, help="virtual seconds per wall second")
    parser.add_argument("--storage", type=Path, help="storage directory of this deployment")
    parser.add_argument("--settings", type=Path, help="settings.ini to use")
    parser.add_argument("-v", "--verbose", action="store_true")
    return parser.parse_args(argv)


def main(name: str, argv: list[str] | None = None) -> int:
    args = parse_args(name, argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format=f"{name} %(levelname)s %(name)s: %(message)s")
    try:
        settings = load_settings(args.settings)
        overrides = {"gds": {}, "runtime": {}}
        if args.address:
            overrides["gds"]["address"] = args.address
        if args.port:
            overrides["gds"]["port"] = args.port
        if args.framing:
            overrides["gds"]["framing"] = args.framing
        if args.acceleration:
            overrides["runtime"]["acceleration"] = args.acceleration
        settings = settings.with_overrides(**overrides)
        from Fw.settings import SCHEMA
        for section, items in overrides.items():
            for key, value in items.items():
                SCHEMA[section][key][0](str(value))  # the same checks as settings.ini
    except (SettingsError, ValueError) as error:
        print(f"{name}: error: {error}", file=sys.stderr)
        return 2
    from Fw.packets import type_codec
    time_base = type_codec("TimeBase").value_of(settings.get("runtime", "time_base"))
    runtime = Runtime(paced=True, acceleration=settings.get("runtime", "acceleration"),
                      time_base=time_base)
    system = composition(name)
    if system is not None:
        # A composition of deployments (Deployment/<name>/system.py): each keeps its own
        # storage folder under the root.
        storage = args.storage or settings.path_of("storage", "root")
        storage.mkdir(parents=True, exist_ok=True)
        deployment = system(runtime, settings=settings, storage_root=storage, ground_link=True)
    else:
        storage = args.storage or settings.path_of("storage", "root") / name
        storage.mkdir(parents=True, exist_ok=True)
        deployment = Deployment(name, runtime, settings=settings, storage=storage,
                                options={"ground_link": True})
    deployment.start()

    def stop(signum, frame):
        runtime.stop()
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    try:
        runtime.run_forever()
    finally:
        deployment.stop()
    return 0
