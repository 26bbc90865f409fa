"""SSP 1.0 parameter values files (.ssv): one ssv:ParameterSet of Real parameters, each with
its unit and, optionally, annotations (SSP 1.0 section 7: ssc:Annotations with a type URI
of the writer's choosing).  The identification writes its estimates here with their
1-sigma uncertainty; ``subjugator run --parameters`` reads them back."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from xml.dom import minidom
from xml.etree import ElementTree as ET

from subjugator.errors import SystemFileError

from .model import NAMESPACES, SSC_NS, SSV_NS
from .model import qualified as _q

#: The annotation type of an estimate's uncertainty.
UNCERTAINTY_TYPE = "org.subjugator.uncertainty"


@dataclass(frozen=True)
class ParameterValue:
    """One Real parameter: value, unit, and annotations (name -> text) such as its sigma."""

    name: str
    value: float
    unit: str | None = None
    annotations: dict[str, str] = field(default_factory=dict)


def write_ssv(name: str, values: list[ParameterValue], path: Path | str) -> None:
    """Write ``values`` as the ParameterSet ``name``; each annotation is an attribute of one
    <uncertainty> element inside an ssc:Annotation of type UNCERTAINTY_TYPE."""
    for prefix, uri in NAMESPACES.items():
        ET.register_namespace(prefix, uri)
    root = ET.Element(_q("ssv", "ParameterSet"), {"version": "1.0", "name": name})
    parameters = ET.SubElement(root, _q("ssv", "Parameters"))
    for item in values:
        node = ET.SubElement(parameters, _q("ssv", "Parameter"), {"name": item.name})
        real = {"value": repr(float(item.value))}
        if item.unit:
            real["unit"] = item.unit
        ET.SubElement(node, _q("ssv", "Real"), real)
        if item.annotations:
            annotations = ET.SubElement(node, _q("ssc", "Annotations"))
            annotation = ET.SubElement(annotations, _q("ssc", "Annotation"), {"type": UNCERTAINTY_TYPE})
            ET.SubElement(annotation, "uncertainty", dict(item.annotations))
    text = minidom.parseString(ET.tostring(root, encoding="unicode")).toprettyxml(indent="  ")
    Path(path).write_text(text, encoding="utf-8")


def read_ssv(path: Path | str) -> list[ParameterValue]:
    """The Real parameters of an .ssv file, with their annotations; one clear message if
    the file is not one."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as error:
        raise SystemFileError(f"{path}: not a readable parameter values file: {error}") from None
    if root.tag != f"{{{SSV_NS}}}ParameterSet":
        raise SystemFileError(f"{path}: root element is {root.tag!r}, not ssv:ParameterSet")
    values = []
    for node in root.iter(f"{{{SSV_NS}}}Parameter"):
        name = node.get("name")
        real = node.find(f"{{{SSV_NS}}}Real")
        if not name or real is None or real.get("value") is None:
            raise SystemFileError(f"{path}: parameter {name!r} has no ssv:Real value")
        try:
            value = float(real.get("value"))
        except ValueError:
            raise SystemFileError(f"{path}: parameter {name} = {real.get('value')!r}: not a number") from None
        annotations = {}
        for annotation in node.iter(f"{{{SSC_NS}}}Annotation"):
            if annotation.get("type") == UNCERTAINTY_TYPE:
                for child in annotation:
                    annotations.update(child.attrib)
        values.append(ParameterValue(name, value, real.get("unit"), annotations))
    return values
