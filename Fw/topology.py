"""Builds a running deployment from an FPP `deployment topology`.

Instances, base ids, queue sizes and connections all come from the model. Each
component's implementation is found by convention: component `Svc.CmdDispatcher`
defined in `Svc/CmdDispatcher/CmdDispatcher.fpp` is class `CmdDispatcher` of
module `Svc.CmdDispatcher.CmdDispatcher`. Per-deployment configuration (file
paths, rate dividers, link addresses) lives in `Deployment/<Name>/Top/<Name>Topology.py`
as `configure(deployment)`, the counterpart of F Prime's `configureTopology()`.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import fpp

from Fw.component import ComponentBase
from Fw.model import PROJECT_ROOT, FppModelError, project_model, source_file
from Fw.runtime import Runtime


class TopologyError(Exception):
    pass


def implementation_class(model: fpp.Model, component_symbol) -> type:
    """The Python class implementing a component, found by the folder convention."""
    module_name, class_name = _implementation_name(model, component_symbol)
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as error:
        raise TopologyError(f"component {component_symbol.qualified_name}: no implementation "
                            f"module {module_name} ({error})") from None
    cls = getattr(module, class_name, None)
    if cls is None:
        raise TopologyError(f"module {module_name} has no class {class_name}")
    return cls


# Per analysed model (kept alive by its entry, so its id is not reused): what the model says
# about each component and topology, read once. The analysis's maps are rebuilt on every
# access (milliseconds each), and a simulated system builds its deployments from them every
# time it starts. The classes themselves are looked up again on every call, so a module
# reloaded or patched in a test is seen.
_model_facts: dict[int, tuple[fpp.Model, dict]] = {}


def _facts(model: fpp.Model) -> dict:
    entry = _model_facts.get(id(model))
    if entry is None or entry[0] is not model:
        entry = _model_facts[id(model)] = (model, {})
    return entry[1]


def _implementation_name(model: fpp.Model, component_symbol) -> tuple[str, str]:
    """(module, class) of a component's implementation: its .fpp file's path, its name."""
    facts = _facts(model)
    key = ("component", component_symbol.qualified_name)
    if key not in facts:
        comp = model.analysis.component_map[component_symbol]
        path = source_file(comp.node)
        try:
            rel = path.with_suffix("").relative_to(PROJECT_ROOT)
        except ValueError:
            raise TopologyError(f"{path}: component {component_symbol.qualified_name} is "
                                f"outside the project") from None
        facts[key] = (".".join(rel.parts), comp.node.name)
    return facts[key]


def optional_module(module_name: str):
    """The module, or None if it does not exist (an error inside it still raises)."""
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as error:
        if error.name != module_name:
            raise
        return None


def topology_symbol(model: fpp.Model, name: str):
    sym = model.lookup(f"{name}.{name}", kind=fpp.Symbol.Topology) or \
        model.lookup(name, kind=fpp.Symbol.Topology)
    if sym is None:
        raise TopologyError(f"no topology {name} in the FPP model")
    return sym


@dataclass
class ConnectionRecord:
    source: str
    source_port: str
    source_num: int
    target: str
    target_port: str
    target_num: int


class Deployment:
    """A deployment's component instances, wired as its FPP topology says."""

    def __init__(self, name: str, runtime: Runtime, *, settings=None, storage: Path | None = None,
                 options: dict[str, Any] | None = None):
        self.name = name
        self.runtime = runtime
        self.settings = settings
        self.storage = Path(storage) if storage else None
        self.options = dict(options or {})
        self.instances: dict[str, ComponentBase] = {}
        self.connections: list[ConnectionRecord] = []
        self.started = False
        self._build()

    def __getitem__(self, name: str) -> ComponentBase:
        return self.instances[name]

    def _build(self) -> None:
        model = project_model()
        instances, connections = self._plan(model)
        for name, symbol, base_id, queue_size in instances:
            cls = implementation_class(model, symbol)
            self.instances[name] = cls(name, base_id, queue_size)
        for fields in connections:
            record = ConnectionRecord(*fields)
            source = self.instances[record.source]
            target = self.instances[record.target]
            source.set_output(record.source_port, record.source_num,
                              target.input_entry(record.target_port, record.target_num))
            self.connections.append(record)

    def _plan(self, model: fpp.Model) -> tuple[list, list]:
        """The topology's component instances (name, symbol, base id, queue size) and its
        connections (ConnectionRecord fields), read from the model once per model."""
        facts = _facts(model)
        key = ("topology", self.name)
        if key not in facts:
            topology = model.analysis.topology_map[topology_symbol(model, self.name)]
            instances = [(inst.unqualified_name, inst.component_symbol, inst.base_id,
                          inst.queue_size) for inst in topology.instance_map
                         if isinstance(inst, fpp.InterfaceInstance.Component)]
            connections = []
            for conns in topology.connection_map.values():
                for c in conns:
                    src = c.from_.port
                    dst = c.to.port
                    connections.append((
                        src.interface_instance.unqualified_name, src.port_instance.unqualified_name,
                        self._port_number(topology, src, c),
                        dst.interface_instance.unqualified_name, dst.port_instance.unqualified_name,
                        self._port_number(topology, dst, c)))
            facts[key] = (instances, connections)
        return facts[key]

    def _port_number(self, topology, end, connection) -> int:
        number = topology.get_port_number(end.port_instance, connection)
        if number is None:
            if end.port_instance.array_size > 1:
                # FPP left it to us: guessing would wire a component to another's port.
                raise TopologyError(f"{self.name}: connection at {end.qualified_name} has no "
                                    f"port number ({connection.from_.loc.display})")
            number = 0
        return number

    def configure(self) -> None:
        """Runs the deployment's own configure(deployment) hook, if it has one."""
        module = optional_module(f"Deployment.{self.name}.Top.{self.name}Topology")
        if module is not None:
            module.configure(self)

    def start(self) -> None:
        """configureTopology (which reads the parameter file, as F Prime's setupTopology calls
        prmDb.readParamFile()), regCommands, loadParameters, startTasks — F Prime's order. An
        active component's `preamble()` runs on its own thread when it starts, as in F Prime;
        a passive or queued one's (F Prime has none) right after the tasks start."""
        if self.started:
            return
        for component in self.instances.values():
            component.runtime = self.runtime
        self.configure()
        for component in self.instances.values():
            if component.SPEC.special_port("cmd_reg") is not None and \
                    component._is_connected(component.SPEC.special_port("cmd_reg").name, 0):
                component.regCommands()
        for component in self.instances.values():
            port = component.SPEC.special_port("prm_get")
            if port is not None and component._is_connected(port.name, 0):
                component.loadParameters()
        for component in self.instances.values():
            component.start(self.runtime)
        for component in self.instances.values():
            if component.SPEC.kind != "active":
                component.preamble()
        self.started = True

    def stop(self) -> None:
        """Stops every component: shutdown hooks (sockets, timers), then power off."""
        for component in self.instances.values():
            hook = getattr(component, "shutdown", None)
            if hook is not None:
                hook()
        for component in self.instances.values():
            component.halt()

    def tap(self, instance: str, port: str, num: int, observer) -> None:
        """Calls observer(*args) on every call of an output port, before its target (if any)."""
        component = self.instances[instance]
        target = component._out[port][num]

        def tapped(*args):
            observer(*args)
            return target(*args) if target is not None else None
        component.set_output(port, num, tapped)

    def command(self, mnemonic: str, *args, cmd_seq: int = 0) -> None:
        """Sends a command straight to its component (for in-process tests and dry runs)."""
        instance, _, command = mnemonic.rpartition(".")
        component = self.instances[instance.rsplit(".", 1)[-1]]
        component.send_command(component.opcode(command), cmd_seq, *args)
