"""`test`: every command of a dictionary sent to the simulated system (Ground.simulation) in
virtual time, through the RCE's real dispatcher as the ground sends it (HBS commands relayed
over the serial line), with packets built from the dictionary alone.

Each command runs on a fresh system (its set-up from setup_table first): the nominal case,
then one case per boundary value of each argument, the specials, then malformed packets
(one byte short, one byte long, each invalid encoding of an argument). Each case records the
response (the dispatcher's status to the ground, else its OpCodeCompleted/OpCodeError event),
the events raised, any fault in a component and the virtual time taken; afterwards every
deployment's CMD_NO_OP must still be answered. A valid value refused where the nominal case
was accepted is retried on a fresh system first (unless the table declares the refusal):
what an earlier case left behind (a sequence still running, a staged load) is not the
value's fault.
"""
from __future__ import annotations

import collections
import fnmatch
import tempfile
import time
from pathlib import Path
from typing import Callable

import fpp

from Fw.model import project_model
from Fw.topology import topology_symbol
from Fw.types import SerializationError
from Ground.dictionary.cases import (ACCEPTED, ACCEPTED_FRESH, CONTRADICTION, FINDINGS, HANG,
                                     REFUSED, REFUSED_UNJUDGED, CaseResult,
                                     build_cases, judge, probe_cases, reason)
from Ground.dictionary.load import CommandDef, Dictionary
from Ground.dictionary.seqgen import compile_all
from Ground.dictionary.session import GROUND_PORT, NOOP_LIMIT_S, Session, first_boot, quiet_logs
from Ground.dictionary.setup_table import Before, NotExercised, SetUp, Staged, entry_for

# The systems Ground.simulation runs (it composes Deployment/Sim).
SYSTEMS = ("Sim",)
BEFORE_SETTLE_S = 0.5    # what a set-up command started (a sequence's first record) is done
RECOVER_S = 60.0         # a deployment may take this long to answer again (an HBS reboot)


class SetUpFailed(Exception):
    pass


def component_types(deployments) -> dict[str, str]:
    """<deployment>.<instance> -> the instance's component, from the FPP model."""
    model = project_model()
    out = {}
    for deployment in deployments:
        topology = model.analysis.topology_map[topology_symbol(model, deployment)]
        for inst in topology.instance_map:
            if isinstance(inst, fpp.InterfaceInstance.Component):
                out[inst.qualified_name] = inst.component_symbol.qualified_name
    return out


# --------------------------------------------------------------- one command
class CommandRun:
    def __init__(self, dictionary: Dictionary, command: CommandDef, setup: SetUp | None,
                 root: Path, noops: list[CommandDef], compiled: dict,
                 template: Path | None = None):
        self.dictionary = dictionary
        self.command = command
        self.setup = setup
        self.root = root
        self.noops = noops
        self.compiled = compiled          # (language, text) -> bytes or SetUpFailed, per run
        self.template = template          # the storage every fresh system starts from
        self.limit_s = setup.limit_s if setup else SetUp("").limit_s
        self.simulated_s = 0.0
        self.sessions = 0

    def fresh(self) -> Session:
        session = Session(self.root, self.template)
        self.sessions += 1
        try:
            if self.setup is not None:
                self._prepare(session)
        except BaseException:
            self._close(session)
            raise
        return session

    def _close(self, session: Session) -> None:
        self.simulated_s += session.now_s()
        session.close()

    def _prepare(self, session: Session) -> None:
        for staged in self.setup.files:
            owner = staged.deployment or self.command.deployment
            target = session.storage(owner) / staged.path.lstrip("/")
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(self._contents(staged))
        for before in self.setup.before:
            self._before(session, before)
        if self.setup.before:
            session.sim.run(BEFORE_SETTLE_S)
        if self.setup.prepare is not None:
            try:
                self.setup.prepare(session.storage(self.command.deployment))
            except Exception as error:  # noqa: BLE001 - any failure of the set-up is reported
                raise SetUpFailed(f"set-up preparation failed: {type(error).__name__}: "
                                  f"{error}") from None

    def _contents(self, staged: Staged) -> bytes:
        if staged.sequence is None and staged.fpy is None:
            return staged.data
        language = ".seq" if staged.sequence is not None else ".fpy"
        text = (staged.sequence or staged.fpy).replace("{deployment}", self.command.deployment)
        if (language, text) not in self.compiled:
            self.compiled.update(compile_texts([(language, text)], self.dictionary.path))
        compiled = self.compiled[language, text]
        if isinstance(compiled, SetUpFailed):
            raise compiled
        return compiled

    def _before(self, session: Session, before: Before) -> None:
        name = before.command if "." in before.command \
            else f"{self.command.instance}.{before.command}"
        command = self.dictionary.commands.get(name)
        if command is None:
            raise SetUpFailed(f"set-up command {name} is not in the dictionary")
        try:
            packet = self.dictionary.command_header(command.opcode) + b"".join(
                a.codec.serialize(v, f"{name} argument {a.name}")
                for a, v in zip(command.args, before.args, strict=True))
        except (SerializationError, ValueError) as error:
            raise SetUpFailed(f"set-up command {name}: {error}") from None
        if not before.wait:
            session.dispatcher.seqCmdBuff_handlerBase(GROUND_PORT, packet, 0)
            return
        outcome = session.send(packet, command.opcode, self.limit_s)
        if outcome.response != "OK" or outcome.faults:
            raise SetUpFailed(f"set-up command {name} answered "
                              f"{outcome.response or 'nothing'}: {reason(outcome)}")

    def noop_check(self, session: Session) -> dict[str, bool]:
        """Whether each deployment still answers its CMD_NO_OP (given time to recover)."""
        answered = {}
        for noop in self.noops:
            packet = self.dictionary.command_header(noop.opcode)
            deadline = session.now_s() + RECOVER_S
            while True:
                outcome = session.send(packet, noop.opcode, NOOP_LIMIT_S)
                if outcome.response == "OK" or session.stuck or session.now_s() >= deadline:
                    break
                # Refused at once (a deployment still booting): ask again a little later.
                session.sim.run(min(NOOP_LIMIT_S, deadline - session.now_s()))
            answered[noop.name] = outcome.response == "OK"
        return answered

    def run(self) -> dict:
        command = self.command
        row = {"name": command.name, "opcode": command.opcode, "setup": self.setup.why if
               self.setup else None, "exercised": False, "reason": None, "cases": [],
               "noop_after": {}, "findings": []}
        wall = time.perf_counter()
        try:
            cases = build_cases(self.dictionary, command, self.setup)
        except (SerializationError, ValueError) as error:
            row["reason"] = f"the set-up table's nominal values do not fit: {error}"
            row["findings"].append({"class": "not exercised", "case": None,
                                    "detail": row["reason"]})
            return row
        try:
            session = self.fresh()
        except SetUpFailed as error:
            row["reason"] = str(error)
            row["findings"].append({"class": "not exercised", "case": None, "detail": str(error)})
            return row
        nominal_ok = None
        try:
            for case in cases:
                if session is None:
                    session = self.fresh()
                outcome = session.send(case.packet, case.opcode, self.limit_s)
                verdict, detail = judge(case, outcome, self.setup)
                if case.kind == "nominal":
                    nominal_ok = verdict == ACCEPTED
                    row["exercised"] = outcome.response is not None
                    if not row["exercised"]:
                        row["reason"] = "its nominal case was never answered"
                if verdict == REFUSED and case.kind != "nominal":
                    if nominal_ok:
                        # Retried on a fresh system: is it the value, or what the cases before
                        # it left (a sequence still running, a staged load)? A refusal the
                        # table declares is not retried: it is expected either way.
                        self._close(session)
                        session = self.fresh()
                        first = outcome.response
                        outcome = session.send(case.packet, case.opcode, self.limit_s)
                        verdict, detail = judge(case, outcome, self.setup)
                        if verdict == ACCEPTED:
                            verdict = ACCEPTED_FRESH
                            detail = f"answered {first} after the cases before it"
                        elif verdict == REFUSED:
                            verdict = CONTRADICTION
                            detail = f"a value its type allows was refused: {detail}"
                    elif verdict == REFUSED:
                        verdict = REFUSED_UNJUDGED
                result = CaseResult(case.kind, case.label, case.argument, outcome.response,
                                    outcome.answered_by, verdict, detail, outcome.elapsed_s,
                                    outcome.events, outcome.faults)
                row["cases"].append(result.__dict__)
                if verdict in FINDINGS:
                    row["findings"].append({"class": verdict, "case": case.label,
                                            "detail": detail})
                if verdict == HANG:
                    # Whether the hung system still answers (a stuck one cannot), then a
                    # fresh one for the rest.
                    if not session.stuck:
                        self._record_noops(row, self.noop_check(session))
                    self._close(session)
                    session = None
            if session is None:
                session = self.fresh()
            self._record_noops(row, self.noop_check(session))
        except SetUpFailed as error:
            row["findings"].append({"class": "not exercised", "case": None, "detail": str(error)})
            row["reason"] = row["reason"] or str(error)
        finally:
            if session is not None:
                self._close(session)
        row["sessions"] = self.sessions
        row["simulated_s"] = round(self.simulated_s, 3)
        row["wall_s"] = round(time.perf_counter() - wall, 3)
        return row

    @staticmethod
    def _record_noops(row: dict, answered: dict[str, bool]) -> None:
        for name, ok in answered.items():
            row["noop_after"][name] = row["noop_after"].get(name, True) and ok
            if not ok and not any(f["class"] == "unresponsive" and name in f["detail"]
                                  for f in row["findings"]):
                row["findings"].append({"class": "unresponsive", "case": None,
                                        "detail": f"{name} was not answered afterwards"})


def compile_text(text: str, dictionary: Path, language: str = ".seq") -> bytes:
    """A set-up sequence compiled against the dictionary with the dry run's compilers:
    fprime-seqgen for .seq text, fprime-fpyc for Fpy."""
    compiled = compile_texts([(language, text)], dictionary)[language, text]
    if isinstance(compiled, SetUpFailed):
        raise compiled
    return compiled


def compile_texts(texts: list[tuple[str, str]],
                  dictionary: Path) -> dict[tuple[str, str], bytes | SetUpFailed]:
    """compile_text of each (language, text), the .seq ones by one fprime-seqgen run for
    them all (Ground.dictionary.seqgen); what does not compile maps to its SetUpFailed."""
    from Ground.seqcheck import compile_fpy
    texts = list(dict.fromkeys(texts))
    out: dict[tuple[str, str], bytes | SetUpFailed] = {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        jobs = []
        for n, (language, text) in enumerate(texts):
            source, binary = folder / f"setup-{n}{language}", folder / f"setup-{n}.bin"
            source.write_text(text)
            if language == ".fpy":
                problems = compile_fpy(source, dictionary, binary)
                out[language, text] = SetUpFailed(
                    f"set-up sequence does not compile: {problems[0]}") if problems \
                    else binary.read_bytes()
            else:
                jobs.append(((language, text), source, binary))
        problems = compile_all([(source, binary) for _, source, binary in jobs], dictionary)
        for (key, _, binary), problem in zip(jobs, problems):
            out[key] = SetUpFailed(f"set-up sequence does not compile: {problem}") \
                if problem is not None else binary.read_bytes()
    return out


def staged_texts(entries) -> list[tuple[str, str]]:
    """The (language, text) of every sequence the set-up entries stage, as CommandRun writes
    them (entries: (command, entry) pairs)."""
    texts = []
    for command, entry in entries:
        if not isinstance(entry, SetUp):
            continue
        for staged in entry.files:
            if staged.sequence is not None or staged.fpy is not None:
                language = ".seq" if staged.sequence is not None else ".fpy"
                text = (staged.sequence or staged.fpy).replace("{deployment}",
                                                               command.deployment)
                texts.append((language, text))
    return texts


# ----------------------------------------------------------------------- run
def exercise(dictionary: Dictionary, *, system: str = "Sim", only: str | None = None,
             progress: Callable[[int, int, str], None] | None = None,
             template: Path | None = None) -> dict:
    """Runs every command of the dictionary (or those matching the glob `only`).

    template: the storage a first boot left (session.first_boot), which every fresh system
    starts from and which is only read; None boots once for this run to make it."""
    from Deployment.Sim.system import COMPOSES
    wall = time.perf_counter()
    components = component_types(COMPOSES)
    noops = sorted((c for c in dictionary.commands.values() if c.mnemonic == "CMD_NO_OP"),
                   key=lambda c: c.opcode)
    chosen = sorted((c for c in dictionary.commands.values()
                     if only is None or fnmatch.fnmatchcase(c.name, only)), key=lambda c: c.opcode)
    entries = [(c, entry_for(c.name, components.get(c.instance))) for c in chosen]
    rows, simulated = [], 0.0
    with quiet_logs(), tempfile.TemporaryDirectory(prefix="dictionary-test-") as tmp:
        root = Path(tmp)
        if template is None:
            template = first_boot(root)
        # Every set-up sequence of the run compiled at once (one fprime-seqgen run).
        compiled = compile_texts(staged_texts(entries), dictionary.path)
        for index, (command, entry) in enumerate(entries):
            if progress:
                progress(index, len(chosen), command.name)
            component = components.get(command.instance)
            if isinstance(entry, NotExercised):
                rows.append({"name": command.name, "opcode": command.opcode, "setup": None,
                             "exercised": False, "reason": entry.why, "listed": True,
                             "cases": [], "noop_after": {}, "findings": []})
                continue
            run = CommandRun(dictionary, command, entry, root, noops, compiled, template)
            row = run.run()
            row["component"] = component
            simulated += run.simulated_s
            rows.append(row)
        if progress:
            progress(len(chosen), len(chosen), "")
        probes, registered, probe_s = _probes(dictionary, root, only, template)
        simulated += probe_s
    return _summary(dictionary, system, rows, probes, registered, only,
                    simulated, time.perf_counter() - wall)


def _probes(dictionary: Dictionary, root: Path, only: str | None, template: Path):
    session = Session(root, template)
    try:
        registered = session.registered()
        results = []
        if only is None:
            for case in probe_cases(dictionary):
                outcome = session.send(case.packet, case.opcode, NOOP_LIMIT_S)
                verdict, detail = judge(case, outcome, None)
                results.append(CaseResult(case.kind, case.label, None, outcome.response,
                                          outcome.answered_by, verdict, detail,
                                          outcome.elapsed_s, outcome.events,
                                          outcome.faults).__dict__)
        return results, registered, session.now_s()
    finally:
        session.close()


def _summary(dictionary: Dictionary, system: str, rows: list[dict], probes: list[dict],
             registered: set[int], only: str | None, simulated_s: float, wall_s: float) -> dict:
    responses = collections.Counter()
    cases = 0
    for row in rows + [{"cases": probes}]:
        for case in row["cases"]:
            cases += 1
            responses[case["response"] or "no answer"] += 1
    findings = [dict(f, command=row["name"]) for row in rows for f in row["findings"]]
    findings += [{"class": p["verdict"], "command": None, "case": p["label"],
                  "detail": p["detail"]} for p in probes if p["verdict"] in FINDINGS]
    opcodes = set(dictionary.by_opcode())
    hidden = sorted(registered - opcodes)
    for opcode in hidden:
        findings.append({"class": "served but not in the dictionary", "command": None,
                         "case": None, "detail": f"opcode {opcode:#x} is registered with a "
                                                 f"dispatcher but no command has it"})
    listed = [r for r in rows if r.get("listed")]
    exercised = [r for r in rows if r["exercised"]]
    return {
        "system": system,
        "dictionary": str(dictionary.path),
        "only": only,
        "ok": not findings,
        "summary": {
            "commands": len(rows),
            "exercised": len(exercised),
            "listed_not_exercised": len(listed),
            "not_exercised": len(rows) - len(exercised) - len(listed),
            "cases": cases,
            "responses": dict(sorted(responses.items())),
            "findings": dict(collections.Counter(f["class"] for f in findings)),
        },
        "simulated_s": round(simulated_s, 3),
        "wall_s": round(wall_s, 3),
        "findings": findings,
        "commands": rows,
        "probes": probes,
        "registered_not_in_dictionary": [f"{o:#x}" for o in hidden],
        "stale_setup": _stale_setup(dictionary),
    }


def _stale_setup(dictionary: Dictionary) -> list[str]:
    """Table entries naming a command that its component or instance, present in the system,
    does not have (a renamed command would keep its old set-up otherwise). Entries for
    components the system does not contain are not stale: the table serves every system."""
    from Ground.dictionary.setup_table import SETUP
    from Deployment.Sim.system import COMPOSES
    components = component_types(COMPOSES)
    instances = {c.instance for c in dictionary.commands.values()}
    present = set(dictionary.commands)
    present |= {f"{components[c.instance]}.{c.mnemonic}" for c in dictionary.commands.values()
                if c.instance in components}
    owners = set(components.values()) | instances
    return sorted(key for key in SETUP
                  if key not in present and key.rpartition(".")[0] in owners)
