"""The commands of deployments, by their dictionary names, from the FPP model."""
from __future__ import annotations

from dataclasses import dataclass

import fpp

from Fw.model import project_model
from Fw.packets import build_command
from Fw.spec import CommandSpec
from Fw.topology import implementation_class, topology_symbol
from Fw.types import serialize_args


@dataclass(frozen=True)
class Command:
    name: str              # <Deployment>.<instance>.<COMMAND>, as in the dictionary
    opcode: int
    spec: CommandSpec

    def packet(self, *values) -> bytes:
        return build_command(self.opcode, serialize_args(self.spec.args, values, self.name))


def command_table(deployments: list[str] | tuple[str, ...]) -> dict[str, Command]:
    model = project_model()
    table: dict[str, Command] = {}
    for deployment in deployments:
        topology = model.analysis.topology_map[topology_symbol(model, deployment)]
        for inst in topology.instance_map:
            if not isinstance(inst, fpp.InterfaceInstance.Component):
                continue
            spec = implementation_class(model, inst.component_symbol).SPEC
            for local, command in spec.commands.items():
                name = f"{inst.qualified_name}.{command.name}"
                table[name] = Command(name, inst.base_id + local, command)
    return table
