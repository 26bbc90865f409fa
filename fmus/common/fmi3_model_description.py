"""The FMI 3.0 description of a Subjugator FMU, made from its FMI 2.0 one.

The FMI 2.0 modelDescription.xml is the one the model classes generate (pythonfmu's,
completed by :mod:`fmi_model_description`): its variables, units, ranges, starts and
dependencies are the contract.  This module says the same in FMI 3.0's terms, so that
both versions come from one source:

* each ScalarVariable becomes an element of its type: Real -> Float64, Integer ->
  Int32, Boolean, String; value references, causalities, variabilities, initial
  values, units, minima and maxima are kept;
* FMI 3.0 needs one independent variable: ``time`` (Float64, causality independent),
  given the value reference after the largest one in use;
* the ModelStructure names variables by value reference, not by index: each Output
  and InitialUnknown keeps its dependencies, translated;
* the CoSimulation element keeps the model identifier and the FMU-state flags (spelt
  canGetAndSetFMUState and canSerializeFMUState in 3.0), ``guid`` becomes
  ``instantiationToken``;
* a clock that the FMI 2.0 description carries as a vendor annotation
  (clocked_slave.py) becomes a periodic input Clock of intervalVariability ``fixed``,
  after ``time``; the outputs it clocks name it in ``clocks`` and are discrete, and the
  FMU has event mode (``hasEventMode``), where the clock ticks;
* the arrays that it carries as a vendor annotation (fmi3_arrays.py) become array
  variables: a view in place of its elements, a computed output array after every
  other variable.

FMI 3.0, sections 2.4.3 (variables), 2.4.7 (independent variable) and 2.4.8
(ModelStructure), 2.2.9 and 2.4.7.4 (clocks).
"""
from __future__ import annotations

from xml.etree.ElementTree import Element, SubElement

from .clocked_slave import TOOL
from .fmi3_arrays import ELEMENTS
from .fmi3_arrays import TOOL as ARRAYS_TOOL

#: FMI 2.0 type element -> FMI 3.0 variable element.
VARIABLE_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String",
                  "Enumeration": "Enumeration"}
#: Attributes of an FMI 2.0 type element that FMI 3.0 keeps on the variable element.
TYPE_ATTRIBUTES = ("declaredType", "quantity", "unit", "displayUnit", "relativeQuantity", "min", "max",
                   "nominal", "unbounded", "start")
#: Root attributes that FMI 3.0 keeps as they are.
ROOT_ATTRIBUTES = ("modelName", "description", "author", "version", "copyright", "license",
                   "generationTool", "generationDateAndTime", "variableNamingConvention")
#: CoSimulation attributes kept, with their FMI 3.0 spelling.
COSIMULATION_ATTRIBUTES = {"modelIdentifier": "modelIdentifier", "needsExecutionTool": "needsExecutionTool",
                           "canHandleVariableCommunicationStepSize": "canHandleVariableCommunicationStepSize",
                           "canBeInstantiatedOnlyOncePerProcess": "canBeInstantiatedOnlyOncePerProcess",
                           "canGetAndSetFMUstate": "canGetAndSetFMUState",
                           "canSerializeFMUstate": "canSerializeFMUState"}
INDEPENDENT = "time"


def fmi3_model_description(fmi2: Element) -> Element:
    """The FMI 3.0 fmiModelDescription saying what the FMI 2.0 ``fmi2`` root says."""
    root = Element("fmiModelDescription", {"fmiVersion": "3.0", "instantiationToken": fmi2.get("guid")})
    for name in ROOT_ATTRIBUTES:
        if fmi2.get(name) is not None:
            root.set(name, fmi2.get(name))
    cosimulation = fmi2.find("CoSimulation")
    clocks = fmi2.findall(f"VendorAnnotations/Tool[@name='{TOOL}']/Clock")
    attributes = {new: cosimulation.get(old) for old, new in COSIMULATION_ATTRIBUTES.items()
                  if cosimulation.get(old) is not None}
    if clocks:
        attributes["hasEventMode"] = "true"
    SubElement(root, "CoSimulation", attributes)
    for section in ("UnitDefinitions", "LogCategories", "DefaultExperiment"):
        found = fmi2.find(section)
        if found is not None:
            root.append(found)
    scalars = list(fmi2.find("ModelVariables"))
    references = [int(s.get("valueReference")) for s in scalars]
    variables = SubElement(root, "ModelVariables")
    SubElement(variables, "Float64", name=INDEPENDENT, valueReference=str(max(references, default=-1) + 1),
               causality="independent", variability="continuous",
               description="the simulation time")
    clocked = {name: clock.get("valueReference") for clock in clocks for name in clock.get("clocked").split()}
    for clock in clocks:
        SubElement(variables, "Clock", name=clock.get("name"), valueReference=clock.get("valueReference"),
                   description=clock.get("description"), causality="input", intervalVariability="fixed",
                   intervalDecimal=clock.get("intervalDecimal"), shiftDecimal=clock.get("shiftDecimal"))
    arrays = fmi2.findall(f"VendorAnnotations/Tool[@name='{ARRAYS_TOOL}']/Arrays/Array")
    views = [a for a in arrays if a.get("elements")]
    by_name = {scalar.get("name"): scalar for scalar in scalars}
    element_of = {int(by_name[n].get("valueReference")): int(a.get("valueReference"))
                  for a in views for n in a.get("elements").split()}
    first_elements = {a.get("elements").split()[0]: a for a in views}
    for scalar in scalars:
        name = scalar.get("name")
        if name in first_elements:
            array = first_elements[name]
            variables.append(_view(array, [_variable(by_name[n]) for n in array.get("elements").split()]))
        elif int(scalar.get("valueReference")) not in element_of:
            variables.append(_variable(scalar, clocked.get(name)))
    computed = [a for a in arrays if not a.get("elements")]
    for array in computed:
        variables.append(_computed(array))
    _model_structure(SubElement(root, "ModelStructure"), fmi2.find("ModelStructure"), references,
                     {int(scalar.get("valueReference")) for scalar in scalars if scalar.get("name") in clocked},
                     element_of, [(int(a.get("valueReference")),
                                   {int(by_name[n].get("valueReference")) for n in a.get("like").split()})
                                  for a in computed])
    return root


def _view(array: Element, elements: list[Element]) -> Element:
    """A view array: the FMI 3.0 variable of its ``elements`` (their FMI 3.0 elements)
    with one Dimension; what they share (unit, range, variability) is the array's,
    their starts its start, their names and units its ELEMENTS annotation."""
    first = elements[0]
    variable = Element(first.tag, {"name": array.get("name"), "valueReference": array.get("valueReference")})
    for attribute in ("causality", "variability", "initial"):
        if first.get(attribute) is not None:
            variable.set(attribute, first.get(attribute))
    variable.set("description", array.get("description"))
    for attribute in ("unit", "min", "max"):
        values = {e.get(attribute) for e in elements}
        if len(values) == 1 and None not in values:
            variable.set(attribute, values.pop())
    starts = [e.get("start") for e in elements]
    if None not in starts:
        variable.set("start", " ".join(starts))
    names = {"names": " ".join(e.get("name") for e in elements)}
    units = [e.get("unit") for e in elements]
    if None not in units:
        names["units"] = " ".join(units)
    annotation = SubElement(SubElement(variable, "Annotations"), "Annotation", type=ELEMENTS)
    SubElement(annotation, "Elements", names)
    SubElement(variable, "Dimension", start=str(len(elements)))
    return variable


def _computed(array: Element) -> Element:
    """A computed output array: Float64, calculated, one Dimension per dimension."""
    variable = Element("Float64", {"name": array.get("name"), "valueReference": array.get("valueReference"),
                                   "causality": "output", "variability": "continuous", "initial": "calculated",
                                   "description": array.get("description")})
    if array.get("unit"):
        variable.set("unit", array.get("unit"))
    for size in array.get("dimensions").split():
        SubElement(variable, "Dimension", start=size)
    return variable


def _variable(scalar: Element, clock: str | None = None) -> Element:
    """One ScalarVariable as the FMI 3.0 element of its type; ``clock``: the value
    reference of the clock that clocks it, if one does."""
    typed = next(child for child in scalar if child.tag in VARIABLE_TYPES)
    variable = Element(VARIABLE_TYPES[typed.tag], {key: value for key, value in scalar.attrib.items()
                                                    if key != "canHandleMultipleSetPerTimeInstant"})
    if clock is not None:
        variable.set("variability", "discrete")
        variable.set("clocks", clock)
    for attribute in TYPE_ATTRIBUTES:
        if typed.get(attribute) is None:
            continue
        value = typed.get(attribute)
        if typed.tag == "String" and attribute == "start":     # FMI 3.0: a Start child element
            SubElement(variable, "Start", value=value)
        else:
            variable.set(attribute, value)
    return variable


def _model_structure(structure: Element, fmi2: Element | None, references: list[int], clocked: set[int],
                     element_of: dict[int, int], computed: list[tuple[int, set[int]]]) -> None:
    """Outputs and InitialUnknowns, their 1-based indices made value references.

    A clocked variable is no InitialUnknown (fmpy's validation of FMI 3.0 expects none:
    its value is the one of its clock's latest tick).  A view array's elements are one
    unknown, the array, depending on what any of them depends on, an element of an input
    array standing for the array (``element_of``); a computed array (reference, the
    scalars it is like) depends on what those scalars depend on."""
    if fmi2 is None:
        return
    for section, element in (("Outputs", "Output"), ("InitialUnknowns", "InitialUnknown")):
        found = fmi2.find(section)
        #: unknown -> its dependencies in order (None: on every known, no attribute)
        unknowns: dict[int, list[int] | None] = {}
        of_scalar: dict[int, list[int] | None] = {}
        for unknown in [] if found is None else found:
            reference = references[int(unknown.get("index")) - 1]
            if element == "InitialUnknown" and reference in clocked:
                continue
            indices = unknown.get("dependencies")
            dependencies = None if indices is None else [element_of.get(references[int(i) - 1],
                                                                         references[int(i) - 1])
                                                         for i in indices.split()]
            of_scalar[reference] = dependencies
            _merge(unknowns, element_of.get(reference, reference), dependencies)
        for array, like in computed:
            for reference in sorted(like & of_scalar.keys()):
                _merge(unknowns, array, of_scalar[reference])
        for reference, dependencies in unknowns.items():
            attributes = {"valueReference": str(reference)}
            if dependencies is not None:
                attributes["dependencies"] = " ".join(str(d) for d in dependencies)
            SubElement(structure, element, attributes)


def _merge(unknowns: dict[int, list[int] | None], reference: int, dependencies: list[int] | None) -> None:
    """``reference``'s dependencies joined with ``dependencies`` (first seen first, once each)."""
    if reference not in unknowns:
        unknowns[reference] = None if dependencies is None else list(dict.fromkeys(dependencies))
    elif unknowns[reference] is not None:
        unknowns[reference] = None if dependencies is None else list(
            dict.fromkeys(unknowns[reference] + dependencies))
