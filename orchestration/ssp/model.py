"""SSP 1.0 System Structure Descriptions: the data model of the subset the toolkit
reads and writes, and the text form of values that SSP and the command line share."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
#: OMSimulator's annotations (its schema's own URI).
OMS_NS = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
NAMESPACES = {"ssd": SSD_NS, "ssc": SSC_NS, "ssv": SSV_NS, "osp": OSP_NS, "oms": OMS_NS}
#: The name of every component's ssv:ParameterSet: one name, so that a tool that applies
#: parameter sets by name (Ecos) applies all components' bindings together.
PARAMETER_SET_NAME = "scenario"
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


def qualified(prefix: str, tag: str) -> str:
    return f"{{{NAMESPACES[prefix]}}}{tag}"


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
