"""Every project system built by one code path: a SystemDefinition (.definition) becomes
an SSP SystemStructure whose connectors, units and parameter types are the FMU model
classes' own declarations, so a system file cannot disagree with its FMUs.
``write_system_files`` (``subjugator systems``) writes them all to systems/."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Iterable, Mapping

from subjugator.fmus.common.fmi_model_description import UNIT_EXPONENTS
from subjugator.catalog import model_class
from subjugator.paths import SYSTEMS_DIRECTORY
from subjugator.ssp import Component, Connection, Connector, SystemStructure, check_connections, write_ssd

from .definition import Link, Part, SystemDefinition
from .definitions import SYSTEMS

#: Where a system file finds the built FMUs: systems/ and build/fmus/ side by side
#: (subjugator.paths lays out a checkout and an installation's data folder alike).
FMU_FOLDER = "../build/fmus"


@dataclass(frozen=True)
class Declaration:
    """What a model class declares that a system file repeats."""

    connectors: tuple[Connector, ...]     # inputs and outputs: Reals (with units), then Integers
    parameter_types: Mapping[str, str]    # parameter -> Real, Integer, Boolean or String


@cache
def declaration(model_identifier: str) -> Declaration:
    """The FMU's inputs and outputs in declaration order, and its parameters' types."""
    slave = model_class(model_identifier)(instance_name="ssd-writer")
    connectors = ([Connector(s.name, s.causality, "Real", s.unit) for s in slave.specs
                   if s.causality in ("input", "output")]
                  + [Connector(s.name, s.causality, "Integer") for s in slave.integer_specs])
    types = {v.name: type(v).__name__ for v in slave.vars.values() if v.causality.name == "parameter"}
    return Declaration(tuple(connectors), types)


def _typed(part: Part, name: str, value: object, types: Mapping[str, str]) -> tuple[str, object]:
    """A bound value as the FMU's variable types it (a Real written 4.0, never 4)."""
    kind = types.get(name)
    if kind is None:
        raise ValueError(f"component {part.name!r}: FMU {part.fmu} has no parameter {name!r}")
    if kind == "Real":
        return kind, float(value)
    if kind == "Integer":
        if isinstance(value, bool) or int(value) != value:
            raise ValueError(f"component {part.name!r}: parameter {name}={value!r} is not an Integer")
        return kind, int(value)
    return kind, (bool(value) if kind == "Boolean" else str(value))


def component(part: Part) -> Component:
    """The component of ``part``, its FMU the built one beside the system files."""
    declared = declaration(part.fmu)
    connectors = [c for c in declared.connectors if c.name not in part.undeclared]
    parameters = {name: _typed(part, name, value, declared.parameter_types) for name, value in part.parameters.items()}
    return Component(part.name, f"{FMU_FOLDER}/{part.fmu}.fmu", connectors, parameters)


def connections(links: Iterable[Link]) -> list[Connection]:
    return [Connection(link.source, name, link.target, target)
            for link in links for name, target in zip(link.names, link.target_names or link.names, strict=True)]


def build_system(definition: SystemDefinition) -> SystemStructure:
    """The system structure of ``definition``, its connections checked against the
    declared connectors (ssp's check_connections: output to input, one type, one writer)."""
    components = [component(part) for part in definition.parts]
    wired = connections(definition.links)
    check_connections(components, wired, definition.file)
    return SystemStructure(definition.name, components, wired, definition.start_time, definition.stop_time,
                           definition.step_size, worker_threads=definition.worker_threads)


def write_system_files(directory: Path = SYSTEMS_DIRECTORY,
                       definitions: Iterable[SystemDefinition] = SYSTEMS) -> list[Path]:
    """Write each definition's file into ``directory``; the paths written, in order."""
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for definition in definitions:
        path = directory / definition.file
        write_ssd(build_system(definition), path, UNIT_EXPONENTS)
        written.append(path)
    return written
