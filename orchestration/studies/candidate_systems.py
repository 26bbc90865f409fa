"""The system file of a candidate (controller x estimator) on a scenario, taken from the
shipped systems so that whatever they hold (FMUs, wiring, sensors) is what is evaluated.

* the paper's EKF on the paper's plant: the scenario's guidance system with the paper
  EKF (paper.ssd for the circle, the mission's own file otherwise), with the plant
  bindings of the scenario's plant system beyond paper.ssd's
  (realism.system_plant_parameters: the same plant);
* the paper's EKF on a plant whose system has sensor FMUs (dvl, realistic): that system
  with its estimator replaced by the paper's EKF, which reads the same sensor FMUs (and
  their sample counters, so it fuses fresh samples only), so that both estimators see the
  same sensors; the paper EKF has no DVL input, and its heave-rate input ``w_meas``, which
  those systems do not fuse, is the plant's eq 35 heave measurement;
* the adaptive EKF: the scenario's plant system (adaptive.ssd for the paper's plant,
  dvl.ssd, realistic.ssd), whose estimator preset suits that plant; for a mission its
  guidance component is the mission system's, written as a new system file with
  absolute FMU paths into ``generated`` (the same content every time, so --resume keeps
  the runs);
* the controller: a replacement FMU (an alias of orchestration/catalog.py).
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

from fmpy import read_model_description

from subjugator.fmus.common.fmi_model_description import UNIT_EXPONENTS
from subjugator.errors import ConfigurationError
from subjugator.ssp import read_ssd, write_ssd
from subjugator.ssp.model import Connection, Connector
from subjugator.ssp.variants import variant

from .realism import system_plant_parameters
from .scenarios import Scenario

ESTIMATORS = ("ekf", "adaptive")
#: The system of each guidance with the paper's EKF.
GUIDANCE_SYSTEMS = {"circle": "paper", "square": "square", "station_keeping": "station_keeping",
                    "steps": "steps", "survey": "survey"}
#: The system of each plant with the adaptive EKF (its preset for that plant).
ADAPTIVE_SYSTEMS = {"paper": "adaptive", "adaptive": "adaptive", "dvl": "dvl", "realistic": "realistic", "usbl": "usbl"}
#: The plants whose shipped systems measure through sensor FMUs (fmus/sensor/) rather than
#: the plant's own eq 35 outputs; both estimators read those sensors there.
SENSOR_FMU_PLANTS = ("dvl", "realistic", "usbl")
#: The system each plant's bindings are read from: for the paper's plant, adaptive.ssd's,
#: the plant the adaptive EKF runs on there (the paper's vehicle with its unmodelled
#: forces), so that both estimators face the same plant.
PLANT_SYSTEMS = {"paper": "adaptive", "adaptive": "adaptive", "dvl": "dvl", "realistic": "realistic", "usbl": "usbl"}


def candidate_system(scenario: Scenario, estimator: str, systems: Path, generated: Path) -> tuple[Path, dict]:
    """The system file for ``scenario`` with ``estimator``, and the parameters it needs
    beyond the scenario's own."""
    if estimator == "ekf" and scenario.plant in SENSOR_FMU_PLANTS:
        base = _with_paper_ekf(systems / f"{ADAPTIVE_SYSTEMS[scenario.plant]}.ssd", systems / "paper.ssd", generated)
        if scenario.guidance == "circle":
            return base, {}
        return _with_guidance(base, systems / f"{GUIDANCE_SYSTEMS[scenario.guidance]}.ssd", generated), {}
    if estimator == "ekf":
        system = systems / f"{GUIDANCE_SYSTEMS[scenario.guidance]}.ssd"
        return system, system_plant_parameters(PLANT_SYSTEMS[scenario.plant], systems)
    if estimator != "adaptive":
        raise ConfigurationError(f"estimator {estimator!r}: expected one of {', '.join(ESTIMATORS)}")
    base = systems / f"{ADAPTIVE_SYSTEMS[scenario.plant]}.ssd"
    if scenario.guidance == "circle":
        return base, {}
    return _with_guidance(base, systems / f"{GUIDANCE_SYSTEMS[scenario.guidance]}.ssd", generated), {}


def _with_paper_ekf(base: Path, paper: Path, generated: Path) -> Path:
    """``base`` with its estimator replaced by ``paper``'s (the paper's EKF), written into
    ``generated``: the estimator's connections it has no input for are dropped (the DVL's),
    and its heave input is the plant's ``w_meas``."""
    donor = variant(read_ssd(paper)).component("estimator")
    structure = variant(read_ssd(base), replacements={"estimator": Path(donor.source)})
    variables = read_model_description(donor.source, validate=False).modelVariables
    declared = {v.name for v in variables}
    connectors = [Connector(v.name, v.causality, v.type, v.unit or (v.declaredType.unit if v.declaredType else None))
                  for v in variables if v.causality in ("input", "output")]
    connections = [c for c in structure.connections
                   if not ((c.end_element == "estimator" and c.end_connector not in declared)
                           or (c.start_element == "estimator" and c.start_connector not in declared))]
    if not any((c.end_element, c.end_connector) == ("estimator", "w_meas") for c in connections):
        connections.append(Connection("plant", "w_meas", "estimator", "w_meas"))
    components = [dataclasses.replace(c, connectors=connectors) if c.name == "estimator" else c
                  for c in structure.components]
    name = f"{structure.name}_paper_ekf"
    path = generated / f"{base.stem}_paper_ekf.ssd"
    generated.mkdir(parents=True, exist_ok=True)
    out = dataclasses.replace(structure, name=name, components=components, connections=connections,
                              base_directory=generated)
    write_ssd(out, path, UNIT_EXPONENTS)
    return path


def _with_guidance(base: Path, mission: Path, generated: Path) -> Path:
    """``base`` with the guidance component of ``mission``, written into ``generated``."""
    structure = variant(read_ssd(base))
    donor = variant(read_ssd(mission)).component("guidance")
    components = [dataclasses.replace(donor) if c.name == "guidance" else c for c in structure.components]
    name = f"{structure.name}_{mission.stem}"
    path = generated / f"{base.stem}_{mission.stem}.ssd"
    generated.mkdir(parents=True, exist_ok=True)
    out = dataclasses.replace(structure, name=name, components=components, base_directory=generated)
    write_ssd(out, path, UNIT_EXPONENTS)
    return path
