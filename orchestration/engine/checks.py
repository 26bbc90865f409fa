"""A system against its units, before anything is instantiated."""
from __future__ import annotations

from typing import Mapping

from orchestration.errors import SystemFileError
from orchestration.ssp import SystemStructure, check_connections

from .units import VariableInfo


def check_system_fits(system: SystemStructure, variables: Mapping[str, Mapping[str, VariableInfo]]) -> None:
    """What the file alone must get right (connections join declared outputs to
    declared inputs of one type, one writer per input) is ssp's check_connections;
    on top of it: every declared connector is a variable of its FMU with that
    causality, type and (where both state one) unit, so that a drop-in FMU
    working in lbf or degrees is refused rather than silently misread; only
    Real signals are connected (all the master moves); and an input nobody
    writes has a start value.
    """
    check_connections(system.components, system.connections, system.name)
    problems = []
    declared = {c.name: {k.name: k for k in c.connectors} for c in system.components}
    for component in system.components:
        fmu = variables.get(component.name, {})
        for connector in component.connectors:
            variable = fmu.get(connector.name)
            where = f"component {component.name!r}: connector {connector.name!r}"
            if variable is None:
                problems.append(f"{where} ({connector.kind} {connector.type}) is not a variable of its FMU")
            elif variable.causality != connector.kind:
                problems.append(f"{where} is declared {connector.kind}, the FMU's variable is {variable.causality}")
            elif variable.type != connector.type:
                problems.append(f"{where} is declared {connector.type}, the FMU's variable is {variable.type}")
            elif connector.unit and variable.unit and connector.unit != variable.unit:
                problems.append(f"{where} is declared in {connector.unit}, the FMU's variable is in "
                                f"{variable.unit}")
    for c in system.connections:
        kind = declared[c.start_element][c.start_connector].type
        if kind != "Real":
            problems.append(f"connection {c}: only Real signals can be connected, this is {kind}")
    written = {(c.end_element, c.end_connector) for c in system.connections}
    for name, fmu in variables.items():
        for variable in fmu.values():
            if variable.causality == "input" and (name, variable.name) not in written and not variable.has_start:
                problems.append(f"input {name}.{variable.name} is not connected and has no start value")
    if problems:
        raise SystemFileError("the system does not fit its FMUs: " + "; ".join(problems))


def output_signals(variables: Mapping[str, Mapping[str, VariableInfo]]) -> list[str]:
    """The recordable signals "<component>.<Real output>", the names a bound may use."""
    return [f"{name}.{v.name}" for name, fmu in variables.items() for v in fmu.values()
            if v.causality == "output" and v.type == "Real"]
