"""The standard manipulators: parameter overrides at initialisation, and values set
at given times (scheduled events)."""
from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

from subjugator.errors import ParameterError
from subjugator.ssp import Connection, parse_value

from .execution import Execution, Manipulator
from .units import VariableInfo


@dataclass(frozen=True)
class Binding:
    """One value for one variable of one component."""

    component: str
    variable: str
    value: object


def _value_fits(type_name: str, value: object) -> bool:
    """A value of the variable's type (an Integer literal may set a Real)."""
    if type_name == "Real":
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if type_name == "Integer":
        return isinstance(value, int) and not isinstance(value, bool)
    if type_name == "Boolean":
        return isinstance(value, bool)
    return isinstance(value, str)


#: Where a refusal of an unknown name sends the user for the whole list.
EVERY_PARAMETER = "every name: subjugator run --list-parameters"
EVERY_SIGNAL = "every signal: subjugator run --list-signals"


def closest(word: str, candidates: Iterable[str], n: int = 3) -> list[str]:
    """The candidates most like ``word`` (difflib's ratio of at least 0.6), best first."""
    return difflib.get_close_matches(word, list(candidates), n=n, cutoff=0.6)


def settable_names(variables: Mapping[str, Mapping[str, VariableInfo]],
                   connections: Sequence[Connection] = ()) -> dict[str, list[str]]:
    """Per component, the variables a binding may set: parameters, and inputs no connection writes."""
    connected = {(c.end_element, c.end_connector) for c in connections}
    return {component: [v.name for v in fmu.values() if v.causality == "parameter"
                        or (v.causality == "input" and (component, v.name) not in connected)]
            for component, fmu in variables.items()}


def _unknown_name(qualified: str, component: str, name: str,
                  settable: Mapping[str, list[str]]) -> ParameterError:
    """One line for a name that is not a settable variable: the closest valid names."""
    if component in settable:
        close = closest(name, settable[component])
        return ParameterError(f"parameter {qualified}: {component} has no parameter {name!r}; "
                              f"closest: {', '.join(close) if close else 'none'} ({EVERY_PARAMETER})")
    components = ", ".join(settable)
    if not name:        # no component given: the variable of that name (or like it) in any component
        qualified_names = [f"{c}.{v}" for c, names in settable.items() for v in names]
        exact = [q for q in qualified_names if q.partition(".")[2] == component]
        by_variable = {q.partition(".")[2]: q for q in reversed(qualified_names)}
        close = exact or [by_variable[v] for v in closest(component, by_variable)]
        return ParameterError(f"parameter {qualified}: no component {component!r}; a parameter is "
                              f"COMPONENT.VARIABLE: closest: {', '.join(close) if close else 'none'} "
                              f"({EVERY_PARAMETER})")
    close = closest(component, settable)
    return ParameterError(f"parameter {qualified}: no component {component!r}; "
                          + (f"closest: {', '.join(close)}; " if close else "") + f"components are {components}")


#: The component part of a name that sets the variable in every component that has it.
EVERY_COMPONENT = "*"


def expand_every_component(variables: Mapping[str, Mapping[str, VariableInfo]],
                           parameters: Mapping[str, object],
                           connections: Sequence[Connection] = ()) -> list[tuple[str, object]]:
    """``*.variable`` = value as ``component.variable`` = value for every component with that
    settable variable, in stepping order; other names unchanged, in their order.

    A run's noise seed is the use it is made for: ``*.seed`` gives every component with its own
    random stream (the plant and each sensor FMU) the same seed, each stream being told apart
    by its own stream number (fmus/sensor/sensor_fmu.py), so a seed changes every noise at once.
    A ``*`` name that no component has is refused with the closest names."""
    settable = settable_names(variables, connections)
    expanded: list[tuple[str, object]] = []
    for qualified, value in parameters.items():
        component, _, name = qualified.partition(".")
        if component != EVERY_COMPONENT:
            expanded.append((qualified, value))
            continue
        holders = [c for c, names in settable.items() if name in names]
        if not holders:
            every = sorted({v for names in settable.values() for v in names})
            close = closest(name, every)
            raise ParameterError(f"parameter {qualified}: no component has a settable {name!r}; closest: "
                                 f"{', '.join(close) if close else 'none'} ({EVERY_PARAMETER})")
        expanded += [(f"{c}.{name}", value) for c in holders]
    return expanded


def typed_binding(variables: Mapping[str, Mapping[str, VariableInfo]], qualified: str, value: object,
                  connections: Sequence[Connection] = ()) -> Binding:
    """``component.variable`` = value checked against the component's variables.

    A string is read as the SSP literal of the variable's type ("0.6", "3",
    "true"); any other value must already be of that type.  Only parameters
    and unconnected inputs can be set: a connection would overwrite the value.
    An unknown name is refused with the closest valid ones.
    """
    component, _, name = qualified.partition(".")
    variable = variables.get(component, {}).get(name) if name else None
    if variable is None or variable.causality not in ("parameter", "input"):
        raise _unknown_name(qualified, component, name, settable_names(variables, connections))
    for c in connections:
        if (c.end_element, c.end_connector) == (component, name):
            raise ParameterError(f"parameter {qualified}: an input connected to {c.start_element}."
                                 f"{c.start_connector}, which would overwrite the value")
    if isinstance(value, str) and variable.type != "String":
        try:
            value = parse_value(variable.type, value)
        except ValueError:
            raise ParameterError(f"parameter {qualified}={value}: not a valid {variable.type} value") from None
    if not _value_fits(variable.type, value):
        raise ParameterError(f"parameter {qualified} = {value!r}: the variable is {variable.type}")
    return Binding(component, name, value)


def system_bindings(variables: Mapping[str, Mapping[str, VariableInfo]],
                    bound: Iterable[tuple[str, str, object]], replaced: frozenset[str] = frozenset(),
                    strict: bool = False) -> tuple[list[Binding], list[str]]:
    """The system file's parameter bindings (component, variable, typed value), checked
    against the FMUs: the file's type must be the variable's.

    A replacement's parameters are its own: a binding it has no variable for is
    dropped, with one notice per component naming them (``strict``: refused).
    Returns the bindings and the notices.
    """
    bindings, dropped = [], {}
    for component, name, value in bound:
        variable = variables.get(component, {}).get(name)
        if variable is None and component in replaced and not strict:
            dropped.setdefault(component, []).append(name)
            continue
        if variable is None:
            raise ParameterError(f"parameter binding {component}.{name}: the FMU has no such variable")
        if variable.causality not in ("parameter", "input"):
            raise ParameterError(f"parameter binding {component}.{name}: the FMU's variable is "
                                 f"{variable.causality}, not a parameter")
        if not _value_fits(variable.type, value):
            raise ParameterError(f"parameter binding {component}.{name} = {value!r}: the FMU's "
                                 f"variable is {variable.type}")
        bindings.append(Binding(component, name, value))
    notices = [f"component {component!r}: the replacement has no parameter {', '.join(names)}; the system "
               f"file's binding{'s' if len(names) > 1 else ''} of {'them' if len(names) > 1 else 'it'} "
               f"{'are' if len(names) > 1 else 'is'} dropped" for component, names in dropped.items()]
    return bindings, notices


class ParameterOverrides(Manipulator):
    """Sets bindings inside initialisation, before the connected inputs are set, in order (a later
    binding of the same variable wins)."""

    def __init__(self, bindings: Sequence[Binding]) -> None:
        self.bindings = list(bindings)

    def initializing(self, execution: Execution) -> None:
        for binding in self.bindings:
            execution.units[binding.component].set_value(binding.variable, binding.value)


class ScheduledValues(Manipulator):
    """Sets values at given times: each (time, binding) is applied before the first
    communication step that starts at or after that time."""

    def __init__(self, events: Iterable[tuple[float, Binding]]) -> None:
        self.events = sorted(events, key=lambda event: event[0])
        self._next = 0

    def initializing(self, execution: Execution) -> None:
        self._units = execution.units
        self._next = 0

    def step_starting(self, k: int, t: float) -> None:
        while self._next < len(self.events) and self.events[self._next][0] <= t + 1e-12:
            binding = self.events[self._next][1]
            self._units[binding.component].set_value(binding.variable, binding.value)
            self._next += 1
