"""The arrays of a slave's FMI 3.0 form: one variable where FMI 2.0 has a row of scalars.

FMI 2.0 has scalars only; FMI 3.0 has arrays (section 2.4.7.3, ``<Dimension>``).  Where
a block of our scalars is one quantity (the six thrusts, the 12-state estimate), the
FMI 3.0 form has it as one array in their place, and where a quantity is a matrix that
FMI 2.0 cannot carry naturally (the full error covariance) the FMI 3.0 form adds it.
One model class declares both:

* a *view* (:meth:`ArrayDeclarations.declare_array_view`): the array's elements are
  existing scalars, in order; getting or setting the array gets or sets them (the
  wrapper expands it, orchestration/build/native/arrays3.cpp), so both forms compute
  with the same variables, bit for bit;
* a *computed* output (:meth:`ArrayDeclarations.declare_computed_array`): its values
  come from a method of the model when it is got, row-major;

The FMI 2.0 description carries them as a vendor annotation (tool :data:`TOOL`), from
which fmi3_model_description.py makes the FMI 3.0 variables; a view's element names
go with it (an FMI 3.0 ``Annotation``, :data:`ELEMENTS`), so that a master can still
connect an element by its FMI 2.0 name in a system of both versions.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence
from xml.etree.ElementTree import Element, SubElement

#: The vendor annotation's tool name in the FMI 2.0 description.
TOOL = "subjugator-fmi3-arrays"
#: The FMI 3.0 Annotation type that names a view's elements (and their units).
ELEMENTS = "org.subjugator.fmi3.elements"


@dataclass(frozen=True)
class ArraySpec:
    """One array of the FMI 3.0 form (see the module docstring)."""

    name: str
    causality: str
    description: str
    #: A view: the scalars that are its elements, in order.
    elements: tuple[str, ...] = ()
    #: A computed array: its dimensions, its values (row-major) and the scalars whose
    #: dependencies it has.
    shape: tuple[int, ...] = ()
    values: Callable[[], Sequence[float]] | None = None
    like: tuple[str, ...] = ()
    unit: str | None = None

    @property
    def size(self) -> int:
        if self.elements:
            return len(self.elements)
        size = 1
        for n in self.shape:
            size *= n
        return size


class ArrayDeclarations:
    """The FMI 3.0 arrays of a slave (mixed into SubjugatorSlave)."""

    #: How many value references after ``time`` the FMI 3.0 form keeps for other
    #: variables (a clocked slave's clock, clocked_slave.py).
    fmi3_reserved_references = 0

    def declare_array_view(self, name: str, elements: Sequence[str], description: str) -> None:
        """The FMI 3.0 form has the array ``name`` in place of the scalars ``elements``
        (one causality, declared in that order)."""
        causalities = {self.vars[self._reference_of(e)].causality.name for e in elements}
        if len(causalities) != 1:
            raise ValueError(f"array {name}: its elements {', '.join(elements)} are not of one causality")
        self._fmi3_arrays().append(ArraySpec(name, causalities.pop(), description, elements=tuple(elements)))

    def declare_computed_array(self, name: str, shape: Sequence[int], values: Callable[[], Sequence[float]],
                               description: str, like: Sequence[str], unit: str | None = None) -> None:
        """The FMI 3.0 form has the output array ``name`` of ``shape``, its values
        ``values()`` row-major, its dependencies those of the scalars ``like``."""
        self._fmi3_arrays().append(ArraySpec(name, "output", description, shape=tuple(shape), values=values,
                                             like=tuple(like), unit=unit))

    def _fmi3_arrays(self) -> list[ArraySpec]:
        if "_arrays" not in self.__dict__:
            self._arrays: list[ArraySpec] = []
        return self._arrays

    def _reference_of(self, name: str) -> int:
        for reference, variable in self.vars.items():
            if variable.name == name:
                return reference
        raise ValueError(f"array element {name} is no variable of {self.component}")

    def array_references(self) -> list[int]:
        """Each array's value reference: after every variable's, ``time`` and the reserved."""
        first = max(v.value_reference for v in self.vars.values()) + 2 + self.fmi3_reserved_references
        return [first + i for i in range(len(self._fmi3_arrays()))]

    # ------------------------------------------------------- the wrapper's calls
    def fmi3_arrays(self) -> list[tuple[int, list[int] | None, int]]:
        """(value reference, the elements' value references or None if computed, size)."""
        return [(reference, [self._reference_of(e) for e in spec.elements] if spec.elements else None, spec.size)
                for reference, spec in zip(self.array_references(), self._fmi3_arrays())]

    def fmi3_get_array(self, reference: int) -> list[float]:
        """A computed array's values, row-major."""
        for candidate, spec in zip(self.array_references(), self._fmi3_arrays()):
            if candidate == reference and spec.values is not None:
                return [float(v) for v in spec.values()]
        raise ValueError(f"{self.component}: value reference {reference} is no computed array")

    # ------------------------------------------------------------ description
    def array_annotation(self) -> Element | None:
        """The Tool element of the FMI 2.0 description's VendorAnnotations that declares
        the arrays, or None if there are none."""
        if not self._fmi3_arrays():
            return None
        tool = Element("Tool", name=TOOL)
        arrays = SubElement(tool, "Arrays")     # FMI 2.0's schema allows a Tool one element
        for reference, spec in zip(self.array_references(), self._fmi3_arrays()):
            attributes = {"name": spec.name, "valueReference": str(reference), "causality": spec.causality,
                          "description": spec.description}
            if spec.elements:
                attributes["elements"] = " ".join(spec.elements)
            else:
                attributes["dimensions"] = " ".join(str(n) for n in spec.shape)
                attributes["like"] = " ".join(spec.like)
                if spec.unit is not None:
                    attributes["unit"] = spec.unit
            SubElement(arrays, "Array", attributes)
        return tool
