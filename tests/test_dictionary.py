"""The generated dictionaries load through fprime-gds's loaders and match the model;
every command, event, channel and parameter in the model has an implementation."""
import inspect
import re

import fpp
import pytest

from Fw.component import unimplemented
from Fw.model import project_model
from Fw.settings import load_settings
from Fw.topology import implementation_class, topology_symbol
from Ground.build import build, dictionary_path

DEPLOYMENTS = load_settings().get("project", "deployments")


@pytest.fixture(scope="module", autouse=True)
def built():
    build(DEPLOYMENTS, quiet=True)


def instances(deployment):
    model = project_model()
    topology = model.analysis.topology_map[topology_symbol(model, deployment)]
    return [i for i in topology.instance_map if isinstance(i, fpp.InterfaceInstance.Component)]


def all_components():
    model = project_model()
    seen = {}
    for deployment in DEPLOYMENTS:
        for inst in instances(deployment):
            seen[inst.component_symbol.qualified_name] = implementation_class(model, inst.component_symbol)
    return sorted(seen.items())


@pytest.mark.parametrize("deployment", DEPLOYMENTS)
def test_dictionary_loads_through_the_gds_and_matches_the_model(deployment):
    from fprime_gds.common.models.dictionaries import Dictionaries
    d = Dictionaries()
    d.load_dictionaries(str(dictionary_path(deployment)), None, None)
    expected_commands, expected_events, expected_channels = set(), set(), set()
    for inst in instances(deployment):
        cls = implementation_class(project_model(), inst.component_symbol)
        spec = cls.SPEC
        for c in spec.commands.values():
            expected_commands.add((inst.base_id + c.opcode, f"{inst.qualified_name}.{c.name}"))
        for e in spec.events.values():
            expected_events.add((inst.base_id + e.id, f"{inst.qualified_name}.{e.name}"))
        for ch in spec.channels.values():
            expected_channels.add((inst.base_id + ch.id, f"{inst.qualified_name}.{ch.name}"))
    assert {(i, c.get_full_name()) for i, c in d.command_id.items()} == expected_commands
    assert {(i, e.get_full_name()) for i, e in d.event_id.items()} == expected_events
    assert {(i, c.get_full_name()) for i, c in d.channel_id.items()} == expected_channels


@pytest.mark.parametrize("name,cls", all_components(), ids=[n for n, _ in all_components()])
def test_every_handler_is_implemented(name, cls):
    assert unimplemented(cls) == [], f"{name} leaves handlers unimplemented"


@pytest.mark.parametrize("name,cls", all_components(), ids=[n for n, _ in all_components()])
def test_every_event_channel_and_parameter_is_used(name, cls):
    """A dictionary entry no code emits is an entry operators would wait for in vain."""
    source = "".join(inspect.getsource(k) for k in cls.__mro__
                     if k.__module__.split(".")[0] not in ("Fw", "builtins"))
    spec = cls.SPEC
    missing = []
    for e in spec.events.values():
        if not re.search(rf"log_{e.severity}_{e.name}\b", source):
            missing.append(f"event {e.name}")
    for ch in spec.channels.values():
        if not re.search(rf"tlmWrite_{ch.name}\b", source):
            missing.append(f"channel {ch.name}")
    for p in spec.params.values():
        if not re.search(rf"paramGet_{p.name}\b", source):
            missing.append(f"parameter {p.name}")
    assert missing == [], f"{name}: no implementation emits/reads {', '.join(missing)}"


def test_registration_and_command_ports_match():
    """The command pattern must register each component on the port its commands leave by."""
    model = project_model()
    for deployment in DEPLOYMENTS:
        from Fw.runtime import Runtime
        from Fw.topology import Deployment
        d = Deployment(deployment, Runtime())
        send = {c.target: c.source_num for c in d.connections if c.source_port == "compCmdSend"}
        reg = {c.source: c.target_num for c in d.connections if c.target_port == "compCmdReg"}
        assert send == reg
