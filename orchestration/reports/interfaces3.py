"""The FMI 3.0 part of docs/interfaces.md: what an FMU's FMI 3.0 form has where its
FMI 2.0 form has something else.

The FMI 3.0 description is made from the FMI 2.0 one that the model class writes
(fmus/common/fmi3_model_description.py); it is made here the same way, from the class,
so the document says what the built FMI 3.0 FMUs carry.  Every FMI 2.0 variable is
there with its FMI 3.0 type (Real: Float64, Integer: Int32), beside ``time``, except
what this table lists: an array in place of scalars, an array or a clock the FMI 3.0
form adds, and the outputs a clock clocks.  tests/fmu/test_interfaces.py checks the
built FMI 3.0 FMUs against it.
"""
from __future__ import annotations

from dataclasses import dataclass
from xml.etree.ElementTree import Element

from subjugator.fmus.common.fmi3_arrays import ELEMENTS
from subjugator.fmus.common.fmi3_model_description import fmi3_model_description

COLUMNS3 = ("name", "causality", "type", "dimensions", "unit", "replaces", "meaning")
#: The replaces cell of a variable that the FMI 3.0 form adds.
ADDED = "(added)"
NO_UNIT = "-"
NO_DIMENSIONS = "-"
#: FMI 2.0 type -> FMI 3.0 type, for the sentence that precedes each table.
TYPE_NAMES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}


@dataclass(frozen=True)
class Fmi3Row:
    name: str
    causality: str
    type: str
    dimensions: str
    unit: str
    replaces: str
    meaning: str

    def cells(self) -> tuple[str, ...]:
        return (f"`{self.name}`", self.causality, self.type, self.dimensions, self.unit, self.replaces,
                self.meaning.replace("|", "\\|"))


def fmi3_rows(slave) -> tuple[list[Fmi3Row], list[str]]:
    """The rows of ``slave``'s FMI 3.0 form that differ from its FMI 2.0 form, and the
    names of the outputs a clock clocks."""
    description = fmi3_model_description(slave.to_xml())
    rows, clocked = [], []
    for variable in description.find("ModelVariables"):
        dimensions = [d.get("start") for d in variable.findall("Dimension")]
        if variable.tag == "Clock":
            rows.append(Fmi3Row(variable.get("name"), variable.get("causality"), "Clock", NO_DIMENSIONS, "s",
                                ADDED, f"{variable.get('description')}; intervalVariability "
                                       f"{variable.get('intervalVariability')}, interval "
                                       f"{variable.get('intervalDecimal')} s and shift "
                                       f"{variable.get('shiftDecimal')} s by default"))
        elif dimensions:
            rows.append(_array_row(variable, dimensions))
        elif variable.get("clocks"):
            clocked.append(variable.get("name"))
    return rows, clocked


def _array_row(variable: Element, dimensions: list[str]) -> Fmi3Row:
    elements = variable.find(f"Annotations/Annotation[@type='{ELEMENTS}']/Elements")
    replaces = ADDED if elements is None else ", ".join(f"`{n}`" for n in elements.get("names").split())
    return Fmi3Row(variable.get("name"), variable.get("causality"), variable.tag, " x ".join(dimensions),
                   variable.get("unit") or NO_UNIT, replaces, variable.get("description") or "")


def fmi3_section(slave) -> list[str]:
    """The lines of one FMU's FMI 3.0 part (none if its FMI 3.0 form differs in nothing
    but the types and ``time``)."""
    rows, clocked = fmi3_rows(slave)
    if not rows:
        return []
    lines = ["### FMI 3.0 form", "",
             "Every variable above, its type in FMI 3.0's name (" +
             ", ".join(f"{old}: {new}" for old, new in TYPE_NAMES.items() if old != new) +
             "), and `time` (independent); except:", "",
             "| " + " | ".join(COLUMNS3) + " |", "|" + "---|" * len(COLUMNS3)]
    lines += ["| " + " | ".join(row.cells()) + " |" for row in rows]
    if clocked:
        lines += ["", "Clocked outputs (variability discrete, they change only at the clock's ticks): " +
                  ", ".join(f"`{n}`" for n in clocked) + "."]
    return lines + [""]
