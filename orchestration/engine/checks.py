"""A system against its units, before anything is instantiated."""
from __future__ import annotations

from typing import Callable, Mapping

from subjugator.errors import ReplacementError, SystemFileError
from subjugator.ssp import Component, SystemStructure, check_connections

from .units import VariableInfo

#: How many of a refused replacement's problems the message spells out.
PROBLEMS_SHOWN = 4

#: role -> its connectors as {(name, causality)}; the guess of which role an FMU plays.
RoleSignatures = Mapping[str, frozenset[tuple[str, str]]]


def check_system_fits(system: SystemStructure, variables: Mapping[str, Mapping[str, VariableInfo]],
                      replaced: frozenset[str] = frozenset(),
                      roles: Callable[[], RoleSignatures] | None = None) -> None:
    """What the file alone must get right (connections join declared outputs to
    declared inputs of one type, one writer per input) is ssp's check_connections;
    on top of it: each connector is a variable of its FMU with that causality,
    type and (where both state one) unit, so that a drop-in FMU working in lbf
    or degrees is refused rather than silently misread; only Real and Integer
    signals are connected (all the master moves; an Integer travels as an exact
    float64); and an input nobody writes has a start value.

    A component of the file must have every connector the file declares; a
    ``replaced`` one only those the system connects (docs/interfaces.md).  A
    replacement that does not fit is refused with a short sentence first,
    naming the role it looks like (``roles``), then its first problems.
    """
    check_connections(system.components, system.connections, system.name)
    connected = {(c.start_element, c.start_connector) for c in system.connections}
    connected |= {(c.end_element, c.end_connector) for c in system.connections}
    problems: list[str] = []
    for component in system.components:
        found = _connector_problems(component, variables.get(component.name, {}),
                                    connected if component.name in replaced else None)
        if found and component.name in replaced:
            raise ReplacementError(_refusal(component.name, found, variables[component.name], roles), found)
        problems += found
    declared = {c.name: {k.name: k for k in c.connectors} for c in system.components}
    for c in system.connections:
        kind = declared[c.start_element][c.start_connector].type
        if kind not in ("Real", "Integer"):
            problems.append(f"connection {c}: only Real and Integer signals can be connected, this is {kind}")
    written = {(c.end_element, c.end_connector) for c in system.connections}
    for name, fmu in variables.items():
        for variable in fmu.values():
            if (variable.causality == "input" and (name, variable.name) not in written and not variable.has_start
                    and variable.type != "Clock"):       # an input clock is the master's to tick
                problems.append(f"input {name}.{variable.name} is not connected and has no start value")
    if problems:
        raise SystemFileError("the system does not fit its FMUs: " + "; ".join(problems))


def _connector_problems(component: Component, fmu: Mapping[str, VariableInfo],
                        only: set[tuple[str, str]] | None) -> list[str]:
    """What is wrong with the component's connectors (only the connected ones, if ``only``)."""
    problems = []
    for connector in component.connectors:
        if only is not None and (component.name, connector.name) not in only:
            continue
        variable = fmu.get(connector.name)
        where = f"component {component.name!r}: connector {connector.name!r}"
        if variable is None:
            problems.append(f"{where} ({connector.kind} {connector.type}) is not a variable of its FMU")
        elif variable.causality != connector.kind:
            problems.append(f"{where} is declared {connector.kind}, the FMU's variable is {variable.causality}")
        elif variable.type != connector.type:
            problems.append(f"{where} is declared {connector.type}, the FMU's variable is {variable.type}")
        elif connector.unit and variable.unit and connector.unit != variable.unit:
            problems.append(f"{where} is declared in {connector.unit}, the FMU's variable is in {variable.unit}")
    return problems


def _refusal(name: str, problems: list[str], fmu: Mapping[str, VariableInfo],
             roles: Callable[[], RoleSignatures] | None) -> str:
    looks = guess_role(fmu, roles()) if roles else None
    head = (f"component {name!r}: the replacement does not fit"
            + (f"; it looks like a {looks}, not a {name}" if looks and looks != name else "")
            + f" ({len(problems)} connector problem{'s' if len(problems) != 1 else ''})")
    shown = "; ".join(p.split(": ", 1)[1] for p in problems[:PROBLEMS_SHOWN])
    more = f"; and {len(problems) - PROBLEMS_SHOWN} more" if len(problems) > PROBLEMS_SHOWN else ""
    return f"{head}. First: {shown}{more}"


def guess_role(fmu: Mapping[str, VariableInfo], roles: RoleSignatures) -> str | None:
    """The role whose inputs and outputs overlap the FMU's most (Jaccard index), if any do."""
    offered = {(v.name, v.causality) for v in fmu.values() if v.causality in ("input", "output")}
    scores = {role: len(offered & signature) / len(offered | signature)
              for role, signature in roles.items() if offered | signature}
    best = max(scores, key=scores.get, default=None)
    return best if best is not None and scores[best] > 0 else None
