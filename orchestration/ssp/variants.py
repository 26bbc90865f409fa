"""A system file with changes written into it: parameter values, replaced FMUs, another
step.  For tools that read a system file and nothing else (libcosim), the command
line's ``--set``, ``--replace`` and ``--step`` become a variant file."""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Mapping

from fmpy import read_model_description

from subjugator.errors import ParameterError, ReplacementError
from subjugator.ssp.model import SystemStructure, parse_value


def variant(system: SystemStructure, *, parameters: Mapping[str, str] | None = None,
            replacements: Mapping[str, Path] | None = None, step_size: float | None = None) -> SystemStructure:
    """``system`` with absolute FMU sources, ``replacements`` in place of its FMUs, each
    ``component.variable=text`` bound (typed by the FMU's variable), and ``step_size``.

    A replacement's parameters are its own: the file's bindings it has no variable for are
    dropped, as ``run --replace`` drops them (engine/manipulators.system_bindings)."""
    components = {c.name: dataclasses.replace(c, source=str(system.source_path(c)), parameters=dict(c.parameters))
                  for c in system.components}
    for name, path in (replacements or {}).items():
        if name not in components:
            raise ReplacementError(f"replacement names no component of the system: {name}")
        components[name].source = str(Path(path).resolve())
        declared = {v.name for v in read_model_description(components[name].source, validate=False).modelVariables}
        components[name].parameters = {k: v for k, v in components[name].parameters.items() if k in declared}
    for qualified, text in _every_component(parameters or {}, components).items():
        name, _, variable = qualified.partition(".")
        if name not in components or not variable:
            raise ParameterError(f"parameter {qualified}: no component {name!r}; components are "
                                 f"{', '.join(components)}")
        declared = {v.name: v for v in read_model_description(components[name].source, validate=False).modelVariables}
        if variable not in declared or declared[variable].causality not in ("parameter", "input"):
            raise ParameterError(f"parameter {qualified}: {name} has no parameter {variable!r}")
        kind = "Integer" if declared[variable].type == "Enumeration" else declared[variable].type
        try:
            components[name].parameters[variable] = (kind, parse_value(kind, text))
        except ValueError:
            raise ParameterError(f"parameter {qualified}={text}: not a valid {kind} value") from None
    return dataclasses.replace(system, components=list(components.values()),
                               step_size=step_size if step_size is not None else system.step_size)


def _every_component(parameters: Mapping[str, str], components: dict) -> dict[str, str]:
    """``*.variable`` as ``component.variable`` for every component whose FMU declares it
    (engine/manipulators.expand_every_component does the same for a run)."""
    out: dict[str, str] = {}
    for qualified, text in parameters.items():
        name, _, variable = qualified.partition(".")
        if name != "*":
            out[qualified] = text
            continue
        holders = [c for c, component in components.items()
                   if any(v.name == variable and v.causality == "parameter"
                          for v in read_model_description(component.source, validate=False).modelVariables)]
        if not holders:
            raise ParameterError(f"parameter {qualified}: no component has a parameter {variable!r}")
        out.update({f"{c}.{variable}": text for c in holders})
    return out
