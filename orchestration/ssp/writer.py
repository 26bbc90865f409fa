"""Writing an .ssd file with the literal prefixes ``ssd:``, ``ssc:`` and ``ssv:`` and
typed connectors, which is what libcosim's parser needs, while staying valid SSP 1.0."""
from __future__ import annotations

from pathlib import Path
from xml.dom import minidom
from xml.etree import ElementTree as ET

from subjugator.errors import SystemFileError

from .model import FMU_MIME, NAMESPACES, PARAMETER_SET_NAME, Component, SystemStructure
from .model import qualified as _q


def _number(value: float) -> str:
    """An exponent as SSP writes it: 1, -2 (an integer when it is one)."""
    return str(int(value)) if float(value).is_integer() else repr(float(value))


def write_ssd(system: SystemStructure, path: Path | str,
              units: dict[str, dict[str, float]] | None = None) -> None:
    """Write ``system`` with literal ssd:/ssc:/ssv: prefixes and typed connectors.

    Every connector unit is defined in ssd:Units, from ``units`` or else
    from the units the system was read with; libcosim needs neither, but
    SSP 1.0 wants a unit defined where it is used.
    """
    for prefix, uri in NAMESPACES.items():
        ET.register_namespace(prefix, uri)
    root = ET.Element(_q("ssd", "SystemStructureDescription"), {"version": "1.0", "name": system.name})
    node = ET.SubElement(root, _q("ssd", "System"), {"name": system.name})
    elements = ET.SubElement(node, _q("ssd", "Elements"))
    for component in system.components:
        _write_component(elements, component)
    connections = ET.SubElement(node, _q("ssd", "Connections"))
    for connection in system.connections:
        ET.SubElement(connections, _q("ssd", "Connection"), {
            "startElement": connection.start_element, "startConnector": connection.start_connector,
            "endElement": connection.end_element, "endConnector": connection.end_connector})
    _write_system_annotations(node, system)
    _write_units(root, system, {**system.units, **(units or {})})
    _write_experiment(root, system)
    text = minidom.parseString(ET.tostring(root, encoding="unicode")).toprettyxml(indent="  ")
    Path(path).write_text(text, encoding="utf-8")


def _literal(type_name: str, value: object) -> str:
    """A parameter value as ssv writes it."""
    if type_name == "Boolean":
        return str(value).lower()
    return repr(value) if type_name == "Real" else str(value)


def _write_component(elements: ET.Element, component: Component) -> None:
    element = ET.SubElement(elements, _q("ssd", "Component"),
                            {"name": component.name, "type": FMU_MIME, "source": component.source})
    connectors = ET.SubElement(element, _q("ssd", "Connectors"))
    for connector in component.connectors:
        c = ET.SubElement(connectors, _q("ssd", "Connector"), {"name": connector.name, "kind": connector.kind})
        ET.SubElement(c, _q("ssc", connector.type), {} if connector.unit is None else {"unit": connector.unit})
    if component.parameters:
        bindings = ET.SubElement(element, _q("ssd", "ParameterBindings"))
        values = ET.SubElement(ET.SubElement(bindings, _q("ssd", "ParameterBinding")),
                               _q("ssd", "ParameterValues"))
        parameter_set = ET.SubElement(values, _q("ssv", "ParameterSet"),
                                      {"version": "1.0", "name": PARAMETER_SET_NAME})
        parameters = ET.SubElement(parameter_set, _q("ssv", "Parameters"))
        for pname, (type_name, value) in component.parameters.items():
            p = ET.SubElement(parameters, _q("ssv", "Parameter"), {"name": pname})
            ET.SubElement(p, _q("ssv", type_name), {"value": _literal(type_name, value)})


def _write_system_annotations(node: ET.Element, system: SystemStructure) -> None:
    """OMSimulator's fixed-step master on the system (its command line fails without one);
    other tools ignore annotations of a type they do not know."""
    if system.step_size is None:
        return
    annotation = ET.SubElement(ET.SubElement(node, _q("ssd", "Annotations")), _q("ssc", "Annotation"),
                               {"type": "org.openmodelica"})
    information = ET.SubElement(ET.SubElement(annotation, _q("oms", "Annotations")),
                                _q("oms", "SimulationInformation"))
    ET.SubElement(information, _q("oms", "FixedStepMaster"),
                  {"description": "oms-ma", "stepSize": repr(system.step_size),
                   "absoluteTolerance": "0.0001", "relativeTolerance": "0.0001"})


def _write_units(root: ET.Element, system: SystemStructure, known: dict[str, dict[str, float]]) -> None:
    used = sorted({c.unit for comp in system.components for c in comp.connectors if c.unit})
    if not used:
        return
    unit_root = ET.SubElement(root, _q("ssd", "Units"))
    undefined = [u for u in used if u not in known]
    if undefined:
        raise SystemFileError(f"{system.name}: connector units without a definition: {', '.join(undefined)}")
    for unit in used:
        u = ET.SubElement(unit_root, _q("ssc", "Unit"), {"name": unit})
        ET.SubElement(u, _q("ssc", "BaseUnit"), {k: _number(v) for k, v in known[unit].items()})


def _write_experiment(root: ET.Element, system: SystemStructure) -> None:
    experiment = ET.SubElement(root, _q("ssd", "DefaultExperiment"), {
        "startTime": repr(system.start_time),
        **({} if system.stop_time is None else {"stopTime": repr(system.stop_time)})})
    if system.step_size is None:
        return
    annotations = ET.SubElement(experiment, _q("ssd", "Annotations"))
    annotation = ET.SubElement(annotations, _q("ssc", "Annotation"), {"type": "com.opensimulationplatform"})
    algorithm = ET.SubElement(annotation, _q("osp", "Algorithm"))
    fixed_step = {"baseStepSize": repr(system.step_size)}
    if system.worker_threads is not None:
        fixed_step["numWorkerThreads"] = str(system.worker_threads)
    ET.SubElement(algorithm, _q("osp", "FixedStepAlgorithm"), fixed_step)
