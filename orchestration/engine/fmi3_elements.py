"""The elements of an FMI 3.0 FMU's arrays as the master's scalars, and the typed
transfers that move scalars and whole arrays in one fmi3Get or fmi3Set call each.

The master's vector holds scalars.  An FMI 3.0 array (FMI 3.0, section 2.4.7.3) that
names its elements (an Annotation of type ELEMENTS, as our FMUs' views have it:
fmus/common/fmi3_arrays.py) is, to the master, one scalar per element under that name,
so that a system connects ``controller.f_xL`` to ``plant.f_xL`` whether either FMU is
FMI 2.0 (scalars) or FMI 3.0 (elements of ``thrust``).  Getting or setting an array
moves all its elements (FMI 3.0, 2.2.6.2): an input array whose elements are not all
connected sends its start values for the others.  An array without element names is
neither connected nor recorded.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence
from xml.etree import ElementTree as ET

import numpy as np
from fmpy.fmi3 import (fmi3Float32, fmi3Float64, fmi3Int8, fmi3Int16, fmi3Int32, fmi3Int64, fmi3UInt8, fmi3UInt16,
                       fmi3UInt32, fmi3UInt64, fmi3ValueReference)
from fmpy.model_description import ModelVariable

#: The Annotation type that names an array's elements (and their units).
ELEMENTS = "org.subjugator.fmi3.elements"
#: The FMI 3.0 types the master moves as Reals, with their C types.
FLOAT_TYPES = {"Float64": fmi3Float64, "Float32": fmi3Float32}
#: The FMI 3.0 types the master moves as Integers; an Enumeration is got and set as an Int64.
INTEGER_TYPES = {"Int8": fmi3Int8, "UInt8": fmi3UInt8, "Int16": fmi3Int16, "UInt16": fmi3UInt16,
                 "Int32": fmi3Int32, "UInt32": fmi3UInt32, "Int64": fmi3Int64, "UInt64": fmi3UInt64,
                 "Enumeration": fmi3Int64}


@dataclass
class ArrayElement:
    """One element of an FMI 3.0 array, with what the engine reads of a ModelVariable."""

    name: str
    valueReference: int          # the array's
    type: str
    causality: str
    variability: str | None
    unit: str | None
    start: str | None
    description: str
    #: Its place in the array (row-major), the array's number of elements and start values.
    index: int = 0
    size: int = 1
    array_start: tuple[float, ...] | None = None
    clocks: list = field(default_factory=list)
    dimensions: list = field(default_factory=list)


def element_names(description: Path) -> dict[str, tuple[list[str], list[str] | None]]:
    """Each named array's element names and units (None if not given), by the array's name."""
    named = {}
    for variable in ET.parse(description).getroot().find("ModelVariables"):
        elements = variable.find(f"Annotations/Annotation[@type='{ELEMENTS}']/Elements")
        if elements is not None:
            units = elements.get("units")
            named[variable.get("name")] = (elements.get("names").split(), None if units is None else units.split())
    return named


def array_size(variable: ModelVariable) -> int:
    size = 1
    for dimension in variable.dimensions:
        size *= int(dimension.start)
    return size


def with_elements(variables: Sequence[ModelVariable], description: Path) -> list[ModelVariable | ArrayElement]:
    """``variables`` with every array that names its elements replaced by its elements."""
    named = element_names(description)
    expanded: list[ModelVariable | ArrayElement] = []
    for variable in variables:
        if not variable.dimensions or variable.name not in named:
            expanded.append(variable)
            continue
        names, units = named[variable.name]
        size = array_size(variable)
        if len(names) != size:
            raise ValueError(f"array {variable.name} names {len(names)} elements but has {size}")
        starts = None if variable.start is None else str(variable.start).split()
        array_start = None if starts is None else tuple(float(starts[i % len(starts)]) for i in range(size))
        for i, name in enumerate(names):
            expanded.append(ArrayElement(
                name, variable.valueReference, variable.type, variable.causality, variable.variability,
                units[i] if units else variable.unit, None if starts is None else starts[i % len(starts)],
                f"element {i + 1} of {variable.name}: {variable.description or ''}".rstrip(": "), i, size,
                array_start))
    return expanded


class TypedTransfer:
    """The variables of one FMI 3.0 type that move between the master's vector and the FMU
    in one fmi3Get<Type> or fmi3Set<Type> call: the value references (an array's once),
    the values (an array's all), and which of them go to or come from which positions of
    the vector (``slots``, ``positions``)."""

    def __init__(self, kind: str, entries: Sequence[tuple[ModelVariable | ArrayElement, int]]) -> None:
        c_type = FLOAT_TYPES.get(kind) or INTEGER_TYPES[kind]
        self.function = "Int64" if kind == "Enumeration" else kind
        offsets: dict[int, int] = {}
        starts: list[float] = []
        slots: list[int] = []
        for variable, _ in entries:
            reference = variable.valueReference
            element = isinstance(variable, ArrayElement)
            if reference not in offsets:
                offsets[reference] = len(starts)
                if element:
                    starts.extend(variable.array_start or [0.0] * variable.size)
                else:
                    starts.append(0.0)
            slots.append(offsets[reference] + (variable.index if element else 0))
        self.size = len(offsets)
        self.count = len(starts)
        self.references = (fmi3ValueReference * self.size)(*offsets)
        self.buffer = (c_type * self.count)(*(float(v) if kind in FLOAT_TYPES else int(v) for v in starts))
        self.values = np.ctypeslib.as_array(self.buffer)
        self.slots = np.array(slots, dtype=np.intp)
        self.positions = np.array([p for _, p in entries], dtype=np.intp)


def transfers(variables: Sequence[tuple[ModelVariable | ArrayElement, int]]) -> list[TypedTransfer]:
    """One TypedTransfer per type among ``variables`` (variable, position in the vector)."""
    kinds: dict[str, list[tuple[ModelVariable | ArrayElement, int]]] = {}
    for variable, position in variables:
        kinds.setdefault(variable.type, []).append((variable, position))
    return [TypedTransfer(kind, entries) for kind, entries in kinds.items()]
