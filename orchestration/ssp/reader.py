"""Reading an .ssd file: components (name, source), their typed connectors,
connections, parameter bindings with inline ssv:ParameterSet values, units, and
the default experiment with its fixed-step annotation.  Every structural error
is a SystemFileError that names the file and the element."""
from __future__ import annotations

import math
from pathlib import Path
from xml.etree import ElementTree as ET

from subjugator.errors import SystemFileError

from .model import TYPES, Component, Connection, Connector, SystemStructure, parse_value
from .model import qualified as _q

CONNECTOR_KINDS = ("input", "output", "parameter", "calculatedParameter")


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


def read_ssd(path: Path | str) -> SystemStructure:
    """Parse an .ssd file; structural errors raise SystemFileError naming the element."""
    path = Path(path)
    root = _root(path)
    system = root.find(_q("ssd", "System"))
    if system is None:
        raise SystemFileError(f"{path}: no <ssd:System>")
    elements = system.find(_q("ssd", "Elements"))
    components = [_component(node, path) for node in ([] if elements is None else list(elements))]
    names = [c.name for c in components]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise SystemFileError(f"{path}: component names used twice: {', '.join(duplicates)}")
    connections = _connections(system, path)
    check_connections(components, connections, path)
    result = SystemStructure(system.get("name") or root.get("name") or path.stem,
                             components, connections, base_directory=path.parent.resolve())
    result.units = _units(root, path)
    experiment = root.find(_q("ssd", "DefaultExperiment"))
    if experiment is not None:
        _experiment(experiment, path, result)
    return result


def _root(path: Path) -> ET.Element:
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, ValueError, LookupError) as error:   # LookupError: unknown encoding
        raise SystemFileError(f"{path}: not well-formed XML ({error})") from None
    except OSError as error:
        raise SystemFileError(f"{path}: cannot be read ({error.strerror})") from None
    if root.tag != _q("ssd", "SystemStructureDescription"):
        raise SystemFileError(f"{path}: root element is {root.tag}, not ssd:SystemStructureDescription")
    return root


def _component(node: ET.Element, path: Path) -> Component:
    if node.tag != _q("ssd", "Component"):
        raise SystemFileError(f"{path}: element <{node.tag}> is not supported (only ssd:Component)")
    name, source = node.get("name"), node.get("source")
    where = f"{path}: component {name!r}"
    if not name or not source:
        raise SystemFileError(f"{path}: a <ssd:Component> lacks its name or source")
    component = Component(name, source)
    for connector in node.findall(f"{_q('ssd', 'Connectors')}/{_q('ssd', 'Connector')}"):
        declared = _connector(connector, where)
        if any(c.name == declared.name for c in component.connectors):
            raise SystemFileError(f"{where}: connector {declared.name!r} is declared twice")
        component.connectors.append(declared)
    for parameter in node.iter(_q("ssv", "Parameter")):
        pname = parameter.get("name")
        if not pname:
            raise SystemFileError(f"{where}: a <ssv:Parameter> has no name")
        if pname in component.parameters:
            raise SystemFileError(f"{where}: parameter {pname!r} is bound twice")
        component.parameters[pname] = _typed_value(parameter, f"{where}, parameter {pname!r}")
    return component


def _connector(connector: ET.Element, where: str) -> Connector:
    name, kind = connector.get("name"), connector.get("kind")
    if not name:
        raise SystemFileError(f"{where}: a <ssd:Connector> has no name")
    if kind not in CONNECTOR_KINDS:
        raise SystemFileError(f"{where}: connector {name!r} has kind {kind!r}, not one of "
                              f"{', '.join(CONNECTOR_KINDS)}")
    typed = [child for child in connector if child.tag in {_q("ssc", t) for t in TYPES}]
    if len(typed) != 1:
        raise SystemFileError(f"{where}: connector {name!r} needs exactly one ssc type element")
    return Connector(name, kind, typed[0].tag.split("}")[1], typed[0].get("unit"))


def _connections(system: ET.Element, path: Path) -> list[Connection]:
    connections = []
    for node in system.findall(f"{_q('ssd', 'Connections')}/{_q('ssd', 'Connection')}"):
        ends = [node.get(a) for a in ("startElement", "startConnector", "endElement", "endConnector")]
        if not all(ends):
            raise SystemFileError(f"{path}: a <ssd:Connection> lacks one of startElement, "
                                  f"startConnector, endElement, endConnector: {ends}")
        connections.append(Connection(*ends))
    return connections


def _units(root: ET.Element, path: Path) -> dict[str, dict[str, float]]:
    units = {}
    for unit in root.findall(f"{_q('ssd', 'Units')}/{_q('ssc', 'Unit')}"):
        base = unit.find(_q("ssc", "BaseUnit"))
        where = f"{path}: unit {unit.get('name')!r}"
        if not unit.get("name") or base is None:
            raise SystemFileError(f"{where}: a <ssc:Unit> needs a name and a <ssc:BaseUnit>")
        units[unit.get("name")] = {k: _float(base, k, where) for k in base.keys()}
    return units


def _experiment(experiment: ET.Element, path: Path, result: SystemStructure) -> None:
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
