"""SSP 1.0 System Structure Descriptions: the subset the master reads and writes.

Read: components (name, source), their typed connectors, connections,
parameter bindings with inline ssv:ParameterSet values, and the default
experiment with its fixed-step annotation.  Written with the literal
prefixes ``ssd:``, ``ssc:`` and ``ssv:`` and typed connectors, which is what
libcosim's parser needs, while staying valid SSP 1.0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from xml.dom import minidom
from xml.etree import ElementTree as ET

from orchestration.errors import SystemFileError

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
NAMESPACES = {"ssd": SSD_NS, "ssc": SSC_NS, "ssv": SSV_NS, "osp": OSP_NS}
#: Type elements of connectors and parameters (SSP 1.0, ssc:TypeChoice).
TYPES = ("Real", "Integer", "Boolean", "String")
FMU_MIME = "application/x-fmu-sharedlibrary"


@dataclass(frozen=True)
class Connector:
    name: str
    kind: str            # input, output, parameter
    type: str            # Real, Integer, Boolean, String
    unit: str | None = None


@dataclass
class Component:
    name: str
    source: str          # as written in the file (relative to it, or absolute)
    connectors: list[Connector] = field(default_factory=list)
    parameters: dict[str, tuple[str, object]] = field(default_factory=dict)   # name -> (type, value)


@dataclass(frozen=True)
class Connection:
    start_element: str
    start_connector: str
    end_element: str
    end_connector: str

    def __str__(self) -> str:
        return f"{self.start_element}.{self.start_connector} -> {self.end_element}.{self.end_connector}"


@dataclass
class SystemStructure:
    name: str
    components: list[Component]
    connections: list[Connection]
    start_time: float = 0.0
    stop_time: float | None = None
    step_size: float | None = None
    base_directory: Path = Path(".")
    #: osp:FixedStepAlgorithm numWorkerThreads: libcosim's threads (0: the calling thread)
    worker_threads: int | None = None
    #: ssd:Units: unit name -> ssc:BaseUnit exponents (kg, m, s, rad, ...)
    units: dict[str, dict[str, float]] = field(default_factory=dict)

    def component(self, name: str) -> Component:
        for component in self.components:
            if component.name == name:
                return component
        raise KeyError(name)

    def source_path(self, component: Component) -> Path:
        path = Path(component.source)
        return path if path.is_absolute() else (self.base_directory / path).resolve()


# ----------------------------------------------------------------------- reading
def _q(prefix: str, tag: str) -> str:
    return f"{{{NAMESPACES[prefix]}}}{tag}"


def _float(element: ET.Element, attribute: str, where: str, default: float | None = None) -> float | None:
    text = element.get(attribute)
    if text is None:
        return default
    try:
        value = float(text)
    except ValueError:
        raise SystemFileError(f"{where}: {attribute}={text!r} is not a number") from None
    if not math.isfinite(value):
        raise SystemFileError(f"{where}: {attribute}={text!r} is not a finite number")
    return value


def _typed_value(element: ET.Element, where: str) -> tuple[str, object]:
    for type_name in TYPES:
        node = element.find(_q("ssv", type_name))
        if node is not None:
            text = node.get("value")
            if text is None:
                raise SystemFileError(f"{where}: <ssv:{type_name}> has no value")
            try:
                return type_name, parse_value(type_name, text)
            except ValueError as error:
                raise SystemFileError(f"{where}: {error}") from None
    raise SystemFileError(f"{where}: no <ssv:Real|Integer|Boolean|String> value")


def parse_value(type_name: str, text: str) -> object:
    """A value in the text form SSP and the command line share."""
    if type_name == "Real":
        return float(text)
    if type_name == "Integer":
        return int(text)
    if type_name == "Boolean":
        if text.lower() in ("true", "1"):
            return True
        if text.lower() in ("false", "0"):
            return False
        raise ValueError(f"{text!r} is not a Boolean (true/false)")
    return text


def read_ssd(path: Path | str) -> SystemStructure:
    """Parse an .ssd file; structural errors raise SystemFileError naming the element."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, ValueError, LookupError) as error:   # LookupError: unknown encoding
        raise SystemFileError(f"{path}: not well-formed XML ({error})") from None
    except OSError as error:
        raise SystemFileError(f"{path}: cannot be read ({error.strerror})") from None
    if root.tag != _q("ssd", "SystemStructureDescription"):
        raise SystemFileError(f"{path}: root element is {root.tag}, not ssd:SystemStructureDescription")
    system = root.find(_q("ssd", "System"))
    if system is None:
        raise SystemFileError(f"{path}: no <ssd:System>")

    components: list[Component] = []
    elements = system.find(_q("ssd", "Elements"))
    for node in ([] if elements is None else list(elements)):
        if node.tag != _q("ssd", "Component"):
            raise SystemFileError(f"{path}: element <{node.tag}> is not supported (only ssd:Component)")
        name, source = node.get("name"), node.get("source")
        where = f"{path}: component {name!r}"
        if not name or not source:
            raise SystemFileError(f"{path}: a <ssd:Component> lacks its name or source")
        component = Component(name, source)
        for connector in node.findall(f"{_q('ssd', 'Connectors')}/{_q('ssd', 'Connector')}"):
            cname, kind = connector.get("name"), connector.get("kind")
            if not cname:
                raise SystemFileError(f"{where}: a <ssd:Connector> has no name")
            if kind not in ("input", "output", "parameter", "calculatedParameter"):
                raise SystemFileError(f"{where}: connector {cname!r} has kind {kind!r}, not one of "
                                      f"input, output, parameter, calculatedParameter")
            typed = [child for child in connector if child.tag in {_q("ssc", t) for t in TYPES}]
            if len(typed) != 1:
                raise SystemFileError(f"{where}: connector {cname!r} needs exactly one ssc type element")
            type_name = typed[0].tag.split("}")[1]
            if any(c.name == cname for c in component.connectors):
                raise SystemFileError(f"{where}: connector {cname!r} is declared twice")
            component.connectors.append(Connector(cname, kind, type_name, typed[0].get("unit")))
        for parameter in node.iter(_q("ssv", "Parameter")):
            pname = parameter.get("name")
            if not pname:
                raise SystemFileError(f"{where}: a <ssv:Parameter> has no name")
            if pname in component.parameters:
                raise SystemFileError(f"{where}: parameter {pname!r} is bound twice")
            component.parameters[pname] = _typed_value(parameter, f"{where}, parameter {pname!r}")
        components.append(component)
    names = [c.name for c in components]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise SystemFileError(f"{path}: component names used twice: {', '.join(duplicates)}")

    connections: list[Connection] = []
    for node in system.findall(f"{_q('ssd', 'Connections')}/{_q('ssd', 'Connection')}"):
        ends = [node.get(a) for a in ("startElement", "startConnector", "endElement", "endConnector")]
        if not all(ends):
            raise SystemFileError(f"{path}: a <ssd:Connection> lacks one of startElement, "
                                  f"startConnector, endElement, endConnector: {ends}")
        connections.append(Connection(*ends))
    check_connections(components, connections, path)

    result = SystemStructure(system.get("name") or root.get("name") or path.stem,
                             components, connections, base_directory=path.parent.resolve())
    for unit in root.findall(f"{_q('ssd', 'Units')}/{_q('ssc', 'Unit')}"):
        base = unit.find(_q("ssc", "BaseUnit"))
        where = f"{path}: unit {unit.get('name')!r}"
        if not unit.get("name") or base is None:
            raise SystemFileError(f"{where}: a <ssc:Unit> needs a name and a <ssc:BaseUnit>")
        result.units[unit.get("name")] = {k: _float(base, k, where) for k in base.keys()}
    experiment = root.find(_q("ssd", "DefaultExperiment"))
    if experiment is not None:
        result.start_time = _float(experiment, "startTime", f"{path}: DefaultExperiment", 0.0)
        result.stop_time = _float(experiment, "stopTime", f"{path}: DefaultExperiment")
        step = experiment.find(f".//{_q('osp', 'FixedStepAlgorithm')}")
        if step is not None:
            result.step_size = _float(step, "baseStepSize", f"{path}: osp:FixedStepAlgorithm")
            threads = step.get("numWorkerThreads")
            if threads is not None:
                if not threads.isdigit():
                    raise SystemFileError(f"{path}: osp:FixedStepAlgorithm numWorkerThreads={threads!r} "
                                          f"is not a whole number")
                result.worker_threads = int(threads)
        if result.stop_time is not None and not result.stop_time > result.start_time:
            raise SystemFileError(f"{path}: DefaultExperiment: stopTime={result.stop_time!r} is not after "
                                  f"startTime={result.start_time!r}")
        if result.step_size is not None and not result.step_size > 0.0:
            raise SystemFileError(f"{path}: osp:FixedStepAlgorithm: baseStepSize={result.step_size!r} "
                                  f"is not positive")
    return result


def check_connections(components: list[Component], connections: list[Connection], path: Path | str) -> None:
    """What the file alone must get right: each connection joins a declared
    output to a declared input of the same type (and unit, where both state
    one), and no input has two writers."""
    declared = {c.name: {k.name: k for k in c.connectors} for c in components}
    problems = []
    writers: dict[tuple[str, str], Connection] = {}
    for c in connections:
        ends = []
        for element, name, kind in ((c.start_element, c.start_connector, "output"),
                                    (c.end_element, c.end_connector, "input")):
            if element not in declared:
                problems.append(f"connection {c}: no component named {element!r}")
                continue
            connector = declared[element].get(name)
            if connector is None:
                problems.append(f"connection {c}: component {element!r} declares no connector {name!r}")
            elif connector.kind != kind:
                problems.append(f"connection {c}: {element}.{name} is declared {connector.kind}, not {kind}")
            else:
                ends.append(connector)
        if len(ends) == 2 and ends[0].type != ends[1].type:
            problems.append(f"connection {c}: type {ends[0].type} does not match {ends[1].type}")
        elif len(ends) == 2 and ends[0].unit and ends[1].unit and ends[0].unit != ends[1].unit:
            problems.append(f"connection {c}: unit {ends[0].unit} does not match {ends[1].unit}")
        key = (c.end_element, c.end_connector)
        if key in writers:
            problems.append(f"input {c.end_element}.{c.end_connector} has two writers: {writers[key]} and {c}")
        writers.setdefault(key, c)
    if problems:
        raise SystemFileError(f"{path}: " + "; ".join(problems))


# ----------------------------------------------------------------------- writing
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
    known = {**system.units, **(units or {})}
    for prefix, uri in NAMESPACES.items():
        ET.register_namespace(prefix, uri)
    root = ET.Element(_q("ssd", "SystemStructureDescription"), {"version": "1.0", "name": system.name})
    node = ET.SubElement(root, _q("ssd", "System"), {"name": system.name})
    elements = ET.SubElement(node, _q("ssd", "Elements"))
    for component in system.components:
        element = ET.SubElement(elements, _q("ssd", "Component"),
                                {"name": component.name, "type": FMU_MIME, "source": component.source})
        connectors = ET.SubElement(element, _q("ssd", "Connectors"))
        for connector in component.connectors:
            c = ET.SubElement(connectors, _q("ssd", "Connector"),
                              {"name": connector.name, "kind": connector.kind})
            ET.SubElement(c, _q("ssc", connector.type), {} if connector.unit is None else {"unit": connector.unit})
        if component.parameters:
            bindings = ET.SubElement(element, _q("ssd", "ParameterBindings"))
            values = ET.SubElement(ET.SubElement(bindings, _q("ssd", "ParameterBinding")),
                                   _q("ssd", "ParameterValues"))
            parameter_set = ET.SubElement(values, _q("ssv", "ParameterSet"),
                                          {"version": "1.0", "name": f"{component.name}-parameters"})
            parameters = ET.SubElement(parameter_set, _q("ssv", "Parameters"))
            for pname, (type_name, value) in component.parameters.items():
                p = ET.SubElement(parameters, _q("ssv", "Parameter"), {"name": pname})
                text = str(value).lower() if type_name == "Boolean" else repr(value) if type_name == "Real" else str(value)
                ET.SubElement(p, _q("ssv", type_name), {"value": text})
    connections = ET.SubElement(node, _q("ssd", "Connections"))
    for connection in system.connections:
        ET.SubElement(connections, _q("ssd", "Connection"), {
            "startElement": connection.start_element, "startConnector": connection.start_connector,
            "endElement": connection.end_element, "endConnector": connection.end_connector})
    used = sorted({c.unit for comp in system.components for c in comp.connectors if c.unit})
    if used:
        unit_root = ET.SubElement(root, _q("ssd", "Units"))
        undefined = [u for u in used if u not in known]
        if undefined:
            raise SystemFileError(f"{system.name}: connector units without a definition: {', '.join(undefined)}")
        for unit in used:
            u = ET.SubElement(unit_root, _q("ssc", "Unit"), {"name": unit})
            ET.SubElement(u, _q("ssc", "BaseUnit"), {k: _number(v) for k, v in known[unit].items()})
    experiment = ET.SubElement(root, _q("ssd", "DefaultExperiment"), {
        "startTime": repr(system.start_time),
        **({} if system.stop_time is None else {"stopTime": repr(system.stop_time)})})
    if system.step_size is not None:
        annotations = ET.SubElement(experiment, _q("ssd", "Annotations"))
        annotation = ET.SubElement(annotations, _q("ssc", "Annotation"),
                                   {"type": "com.opensimulationplatform"})
        algorithm = ET.SubElement(annotation, _q("osp", "Algorithm"))
        fixed_step = {"baseStepSize": repr(system.step_size)}
        if system.worker_threads is not None:
            fixed_step["numWorkerThreads"] = str(system.worker_threads)
        ET.SubElement(algorithm, _q("osp", "FixedStepAlgorithm"), fixed_step)
    text = minidom.parseString(ET.tostring(root, encoding="unicode")).toprettyxml(indent="  ")
    Path(path).write_text(text, encoding="utf-8")
