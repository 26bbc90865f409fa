"""The FMI 2.0 description of a Subjugator FMU's Real variables, where pythonfmu leaves gaps.

pythonfmu writes a modelDescription.xml that ``fmpy validate`` rejects and
that says less than the contract (docs/interfaces.md): no units, no
UnitDefinitions, no minimum, and a ModelStructure without Outputs or
InitialUnknowns.  This module completes it once for every FMU: the unit
table, the FMI attributes of each causality, and
:func:`complete_model_description`, which :class:`fmi_slave.SubjugatorSlave`
applies to pythonfmu's XML.  Like fmi_slave.py it is generic: it knows FMI,
not the vehicle.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Fmi2Causality, Fmi2Variability
from pythonfmu.enums import Fmi2Initial

#: SI base-unit exponents of every unit the FMUs use (FMI 2.0, section 2.2.2).
UNIT_EXPONENTS: dict[str, dict[str, int]] = {
    "1": {},
    "s": {"s": 1},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "m2": {"m": 2},
    "m2/s2": {"m": 2, "s": -2},
    "m2/s3": {"m": 2, "s": -3},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "rad2": {"rad": 2},
    "rad2/s2": {"rad": 2, "s": -2},
    "rad2/s3": {"rad": 2, "s": -3},
    # Random-walk and white-noise intensities as variance rates (FMI 2.0 base units take
    # integer exponents only): compass bias walk, force and moment noise densities.
    "rad2/s": {"rad": 2, "s": -1},
    "N2.s": {"kg": 2, "m": 2, "s": -3},
    "N2.m2.s": {"kg": 2, "m": 4, "s": -3},
    "1/s": {"s": -1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "kg": {"kg": 1},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "Pa2/s": {"kg": 2, "m": -2, "s": -5},
    "kg/m3": {"kg": 1, "m": -3},
    "kg/m": {"kg": 1, "m": -1},
    "kg.m2": {"kg": 1, "m": 2},
    # PD gains (fmus/controller/pd_fmu.py): stiffness and damping per axis.
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    # The propeller model's thrust and torque coefficients (fmus/common/thruster_model.py).
    "N.s2/rad2": {"kg": 1, "m": 1, "rad": -2},
    "N.m.s2/rad2": {"kg": 1, "m": 2, "rad": -2},
}


@dataclass(frozen=True)
class VariableSpec:
    """One Real variable as the contract (docs/interfaces.md) describes it."""

    name: str
    causality: str          # "parameter", "input" or "output"
    unit: str
    description: str
    start: float | None
    minimum: float | None = None      # smallest legal value (parameters)
    exclusive: bool = False           # True: the minimum itself is illegal
    type: str = "Real"                # "Real" or "Integer" (counters, flags: no unit in FMI 2.0)
    maximum: float | None = None      # largest legal value (Integer inputs: a 0/1 flag)


def fmi_attributes(causality: str, type_name: str = "Real") -> dict:
    """pythonfmu's causality, variability and initial for one of our causalities:
    parameters fixed and exact, inputs and outputs continuous, outputs calculated.
    An Integer cannot be continuous (FMI 2.0 section 2.2.7): its inputs and outputs
    are discrete (they change only at communication points, which is all a
    co-simulation FMU's variables do)."""
    if type_name == "Integer" and causality in ("input", "output"):
        return dict(causality=getattr(Fmi2Causality, causality), variability=Fmi2Variability.discrete,
                    **({"initial": Fmi2Initial.calculated} if causality == "output" else {}))
    if causality == "parameter":
        return dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                    initial=Fmi2Initial.exact)
    if causality == "input":
        return dict(causality=Fmi2Causality.input, variability=Fmi2Variability.continuous)
    if causality == "output":
        return dict(causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                    initial=Fmi2Initial.calculated)
    raise KeyError(f"unknown causality {causality!r}")


def complete_model_description(root: Element, specs: Sequence[VariableSpec],
                               causalities: Iterable[Fmi2Causality],
                               supports_fmu_state: bool, initial_outputs_use_inputs: bool = False) -> Element:
    """pythonfmu's modelDescription ``root``, completed in place: FMU-state flags,
    each Real's unit and minimum, UnitDefinitions, and the ModelStructure.

    ``causalities`` are those of every variable in declaration order (the
    ModelStructure refers to variables by their 1-based index);
    ``initial_outputs_use_inputs``: whether the outputs' initial values are
    computed from the inputs (a controller's are) or from the parameters alone.
    """
    cosimulation = root.find("CoSimulation")
    state = "true" if supports_fmu_state else "false"
    cosimulation.set("canGetAndSetFMUstate", state)
    cosimulation.set("canSerializeFMUstate", state)   # the state is plain JSON (pythonfmu)
    _annotate_reals(root, specs)
    children = list(root)
    root.insert(children.index(cosimulation) + 1, _unit_definitions(specs))
    _write_model_structure(root.find("ModelStructure"), list(causalities), initial_outputs_use_inputs)
    return root


def _annotate_reals(root: Element, specs: Sequence[VariableSpec]) -> None:
    """The unit and the minimum of every declared Real variable; the range of every
    declared Integer (FMI 2.0 gives an Integer no unit)."""
    by_name = {s.name: s for s in specs}
    for node in root.find("ModelVariables"):
        spec = by_name.get(node.get("name"))
        if spec is None:
            continue
        if spec.type == "Integer":
            integer = node.find("Integer")
            for attribute, bound in (("min", spec.minimum), ("max", spec.maximum)):
                if bound is not None:
                    integer.set(attribute, str(int(bound)))
            continue
        real = node.find("Real")
        real.set("unit", spec.unit)
        if spec.minimum is not None:
            real.set("min", repr(float(spec.minimum)))
        if spec.maximum is not None:
            real.set("max", repr(float(spec.maximum)))


def _unit_definitions(specs: Sequence[VariableSpec]) -> Element:
    """UnitDefinitions: each unit used, with its SI base-unit exponents."""
    units = Element("UnitDefinitions")
    for unit in sorted({s.unit for s in specs if s.type == "Real"}):
        SubElement(SubElement(units, "Unit", name=unit), "BaseUnit",
                   {k: str(v) for k, v in UNIT_EXPONENTS[unit].items()})
    return units


def _write_model_structure(structure: Element, causalities: list[Fmi2Causality],
                           initial_outputs_use_inputs: bool) -> None:
    """Outputs and InitialUnknowns, replacing what pythonfmu wrote, with exact dependencies.

    A host that is not told the InitialUnknowns' dependencies must assume each
    depends on every input, and sees an algebraic loop in any feedback system
    (OMSimulator: of size 32 in Figure 3).  Here the initial outputs depend on
    the parameters (all of them: conservative, and no loop can pass through a
    parameter), and on the inputs only where the FMU computes them from the inputs.
    """
    for child in list(structure):
        structure.remove(child)
    def indices(wanted: Fmi2Causality) -> list[int]:
        return [i + 1 for i, causality in enumerate(causalities) if causality == wanted]
    outputs = indices(Fmi2Causality.output)
    if outputs:
        # Outputs change only in doStep: no input reaches them directly.
        node = SubElement(structure, "Outputs")
        for index in outputs:
            SubElement(node, "Unknown", index=str(index), dependencies="")
        knowns = indices(Fmi2Causality.parameter)
        if initial_outputs_use_inputs:
            knowns = sorted(knowns + indices(Fmi2Causality.input))
        node = SubElement(structure, "InitialUnknowns")
        for index in outputs:
            SubElement(node, "Unknown", index=str(index), dependencies=" ".join(map(str, knowns)))


def add_vendor_tools(root: Element, tools: Sequence[Element]) -> Element:
    """``tools`` as the VendorAnnotations of ``root``, where FMI 2.0's schema has them:
    before ModelVariables (FMI 2.0, section 2.2.6).  None: ``root`` as it is."""
    if tools:
        annotations = Element("VendorAnnotations")
        annotations.extend(tools)
        root.insert(list(root).index(root.find("ModelVariables")), annotations)
    return root
