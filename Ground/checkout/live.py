"""The checkout's plan live under the real fprime-gds: `python -m Ground.checkout --gds`.

The GDS (its web UI on loopback with `--gui html`) and the whole system (RCE linked to the GDS,
HBS behind it over the simulated serial line, the plan's world) run paced to the wall clock,
accelerated; every command of the plan goes through the GDS (its pipeline and the
IntegrationTestAPI, as an operator's tools would), so the operator watches the plan's events
and the mobility telemetry in the GDS while it runs. The sols run back to back (the nights and
the waits for the time of sol are skipped: a live plan is watched, not waited for), at the
drive speed given (`--drive-speed`, 1 m/s by default, so a sol's drive takes minutes, not
hours). Writes `<out>/live.json` (each sequence's outcome, the events and telemetry the GDS
received) and exits 0 when every sequence completed.
"""
from __future__ import annotations

import json
import logging
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path

DEFAULT_ACCELERATION = 20.0


class LivePlan:
    def __init__(self, out: Path, *, sols: int = 3, seed: int | None = None, shadow: bool = False,
                 cache_dir: Path | None = None, acceleration: float | None = None,
                 gui: str = "html", gui_port: int | None = None, drive_speed: float = 1.0,
                 baseline: bool = False):
        from Ground.checkout import plan
        self.out = Path(out)
        self.spec = plan.PlanSpec(sols=sols, **({} if seed is None else {"seed": seed}))
        self.shadow, self.cache_dir = shadow, cache_dir
        self.acceleration = acceleration or DEFAULT_ACCELERATION
        self.gui, self.gui_port, self.drive_speed = gui, gui_port, drive_speed
        self.with_localization = not baseline
        self.session = self.system = self.runtime = self.api = self.pipeline = None
        self.thread: threading.Thread | None = None
        self.steps: list[dict] = []

    # ------------------------------------------------------------------ set-up
    def start(self) -> None:
        from Deployment.Sim.system import System
        from Fw.packets import type_codec
        from Fw.runtime import Runtime
        from Fw.settings import load_settings
        from Ground.checkout import plan, runner
        from Ground.session import GdsSession
        self.out.mkdir(parents=True, exist_ok=True)
        world = plan.make_world(self.spec, self.cache_dir)
        self._tmp = tempfile.TemporaryDirectory(prefix="checkout-live-")
        self.compiled = runner.compile_plan_sequences(Path(self._tmp.name),
                                                      runner.plan_sequences(self.spec))
        self.session = GdsSession("Sim", workdir=self.out / "gds", launch_app=False, gui=self.gui,
                                  gui_port=self.gui_port, acceleration=self.acceleration)
        self.session.start()
        settings = load_settings(self.session.settings_file)
        time_base = type_codec("TimeBase").value_of(settings.get("runtime", "time_base"))
        self.runtime = Runtime(paced=True, acceleration=self.acceleration, time_base=time_base)
        storage = self.session.storage
        rce = storage / "Rce"
        for binary, _ in self.compiled.values():
            (rce / "seq").mkdir(parents=True, exist_ok=True)
            shutil.copyfile(binary, rce / "seq" / binary.name)
        (rce / "maps").mkdir(parents=True, exist_ok=True)
        shutil.copyfile(world.map_path, rce / "maps" / "site.cmap")
        plan.write_zones(rce / "zones" / "plan.json", self.spec)
        self.system = System(self.runtime, settings=settings, storage_root=storage,
                             ground_link=True, world=plan.sim_world(self.spec, world))
        # Paced, the localizer's real run takes its host time times the acceleration of
        # virtual time (its timeout is wall-clock): on a loaded host that passes the hub's
        # 60 s for a relayed command's answer and LOC_RUN would be reported failed while it
        # runs. The hub waits as long as the run may take, here: the guard stays a guard.
        _, gl_lines = self.compiled["onboard_gl"]
        run_limit_s = max(float(line.args[2]) for line in gl_lines
                          if line.mnemonic == "Hbs.locLauncher.LOC_RUN")
        self.system.rce["hbsHub"].configure(
            remote="Hbs", command_timeout_s=run_limit_s * self.acceleration + 60.0)
        self.system.start()
        self.thread = threading.Thread(target=self.runtime.run_forever, name="live-runtime",
                                       daemon=True)
        self.thread.start()
        self.api = self._api()

    def _api(self):
        from fprime_gds.common.testing_fw.api import IntegrationTestAPI
        from fprime_gds.executables.cli import ConfigDrivenParser, StandardPipelineParser
        s = self.session
        args, _, _ = ConfigDrivenParser.parse_known_args(
            [StandardPipelineParser],
            arguments=["--dictionary", str(s.dictionary), "--zmq-transport", s.zmq_in, s.zmq_out,
                       "--logs", str(self.out / "api-logs"),
                       "--file-storage-directory", str(s.files)], client=True)
        self.pipeline = StandardPipelineParser.pipeline_factory(args)
        # No test log: its logger prints every message to the console (the GDS keeps its own logs).
        api = IntegrationTestAPI(self.pipeline, None, None)
        api.setup()
        deadline = time.monotonic() + 60
        while True:                      # the deployment connects as a client of the GDS
            try:
                api.send_and_assert_command("Rce.cmdDisp.CMD_NO_OP", timeout=3)
                break
            except AssertionError:
                if time.monotonic() > deadline:
                    raise RuntimeError("the system did not connect to the GDS") from None
        return api

    def stop(self) -> None:
        if self.api is not None:
            try:
                self.api.teardown()
            except Exception:  # noqa: BLE001 - stopping goes on
                pass
        if self.pipeline is not None:
            try:
                self.pipeline.disconnect()
            except Exception:  # noqa: BLE001
                pass
        if self.runtime is not None:
            self.runtime.stop()
        if self.thread is not None:
            self.thread.join(30)
        if self.system is not None:
            self.system.stop()
        if self.session is not None:
            self.session.stop()
        if getattr(self, "_tmp", None) is not None:
            self._tmp.cleanup()

    # ------------------------------------------------------------------ the plan
    def command(self, mnemonic: str, *args, virtual_s: float = 60.0) -> str:
        # A guard against a lost completion, not a pace: a loaded host may run the system far
        # slower than the acceleration asks (a paced runtime then lags, it does not skip).
        timeout = virtual_s / 2.0 + 300.0
        start = time.monotonic()
        try:
            self.api.send_and_assert_command(mnemonic, list(args), timeout=timeout)
            response = "OK"
        except AssertionError:
            response = "FAILED"
        self.steps.append({"command": mnemonic, "args": list(args), "response": response,
                           "wall_s": round(time.monotonic() - start, 3)})
        print(f"  {response:<6} {mnemonic} {' '.join(map(str, args))}", flush=True)
        return response

    def at(self, sol: int, lmst_h: float) -> None:
        """Re-anchors the flight clock (mobility's and the world's) at sol `sol` (1-based),
        `lmst_h`, now: a paced runtime tags with the wall clock, so without this the time of
        sol, and whether the sun is up for the panorama, would follow the host's time of day."""
        from Ground.checkout.runner import anchor_clock
        self.runtime.deliver(anchor_clock, self.system.rce["mobility"], self.system.world, sol,
                             lmst_h)

    def sequence(self, name: str, virtual_s: float) -> str:
        binary, _ = self.compiled[name]
        return self.command("Rce.cmdSeq.CS_RUN", f"/seq/{binary.name}", "BLOCK", virtual_s=virtual_s)

    def run(self) -> dict:
        from Ground.checkout import plan
        wall = time.perf_counter()
        for mnemonic, value in (("Rce.mobility.DRIVE_SPEED_M_S_PRM_SET", self.drive_speed),
                                ("Rce.navCam.WIDTH_PRM_SET", 320), ("Rce.navCam.HEIGHT_PRM_SET", 240),
                                ("Rce.mobility.SHADOW_MODE_PRM_SET", self.shadow)):
            self.command(mnemonic, value)
        outcome = {"start": self.sequence("multisol_start", 60)}
        for sol in range(1, self.spec.sols + 1):
            drive_s = 700.0 / self.drive_speed + 600.0
            self.at(sol, plan.DRIVE_START_LMST_H)
            outcome[f"sol{sol}_drive"] = self.sequence(f"multisol_sol{sol}", drive_s)
            if outcome[f"sol{sol}_drive"] != "OK":
                break
            if self.with_localization:
                self.at(sol, plan.GL_LMST_H)
                outcome[f"sol{sol}_localization"] = self.sequence("onboard_gl", 3600)
        events = self.api.get_event_test_history().retrieve()
        channels = self.api.get_telemetry_test_history().retrieve()
        names = sorted({e.get_template().get_full_name() for e in events})
        seen_channels = sorted({c.get_template().get_full_name() for c in channels})
        applied = [e for e in events if e.get_template().get_full_name()
                   == "Rce.mobility.LocalizationApplied"]
        doc = {"format": "checkout-live/1", "sols": self.spec.sols, "acceleration": self.acceleration,
               "drive_speed_m_s": self.drive_speed, "outcome": outcome,
               "ok": all(v == "OK" for v in outcome.values()) and all(
                   s["response"] == "OK" for s in self.steps),
               "steps": self.steps, "events_received": len(events),
               "event_names": names, "channels_received": len(channels),
               "channel_names": seen_channels, "localizations_applied": len(applied),
               "wall_s": round(time.perf_counter() - wall, 3),
               "gds": {"workdir": str(self.session.workdir),
                       "web_ui": (f"http://127.0.0.1:{self.session.gui_port}/"
                                  if self.session.gui_port else None)}}
        (self.out / "live.json").write_text(json.dumps(doc, indent=1) + "\n")
        return doc


def main(out: Path, *, sols: int = 3, seed: int | None = None, shadow: bool = False,
         cache_dir: Path | None = None, acceleration: float | None = None, gui: str = "html",
         gui_port: int | None = None, drive_speed: float = 1.0, hold_s: float = 0.0,
         start_after_s: float = 0.0) -> int:
    logging.getLogger("fsw.events").setLevel(logging.CRITICAL + 1)
    logging.getLogger("Fw.component").setLevel(logging.ERROR)
    live = LivePlan(out, sols=sols, seed=seed, shadow=shadow, cache_dir=cache_dir,
                    acceleration=acceleration, gui=gui, gui_port=gui_port, drive_speed=drive_speed)
    try:
        live.start()
        s = live.session
        print(f"GDS on 127.0.0.1:{s.port}; the system connected; plan of {sols} sol(s) at "
              f"{live.acceleration:g}x", flush=True)
        if s.gui_port:
            print(f"web UI: http://127.0.0.1:{s.gui_port}/", flush=True)
        print(f"watch with fprime-cli:\n  fprime-cli events --dictionary {s.dictionary} "
              f"--zmq-transport {s.zmq_in} {s.zmq_out}", flush=True)
        if start_after_s > 0:
            print(f"the plan starts in {start_after_s:g} s", flush=True)
            time.sleep(start_after_s)     # time for the operator to open the web UI
        doc = live.run()
        print(f"{'PASS' if doc['ok'] else 'FAIL'}: {doc['outcome']}; {doc['events_received']} "
              f"events and {doc['channels_received']} telemetry values through the GDS; "
              f"{doc['wall_s']:.1f} s wall; {out / 'live.json'}", flush=True)
        if hold_s > 0:
            time.sleep(hold_s)           # leave the GDS up a while for the operator
        return 0 if doc["ok"] else 1
    except RuntimeError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    finally:
        live.stop()
