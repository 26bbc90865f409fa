"""The system file of a candidate (controller x estimator) on a scenario, taken from the
shipped systems so that whatever they hold (FMUs, wiring, sensors) is what is evaluated.

* the paper's EKF: the scenario's guidance system with the paper EKF (paper.ssd for the
  circle, the mission's own file otherwise), with the plant bindings of the scenario's
  plant system beyond paper.ssd's (realism.system_plant_parameters: the same plant);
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

from subjugator.fmus.common.fmi_model_description import UNIT_EXPONENTS
from subjugator.errors import ConfigurationError
from subjugator.ssp import read_ssd, write_ssd
from subjugator.ssp.variants import variant

from .realism import system_plant_parameters
from .scenarios import Scenario

ESTIMATORS = ("ekf", "adaptive")
#: The system of each guidance with the paper's EKF.
GUIDANCE_SYSTEMS = {"circle": "paper", "square": "square", "station_keeping": "station_keeping",
                    "steps": "steps", "survey": "survey"}
#: The system of each plant with the adaptive EKF (its preset for that plant).
ADAPTIVE_SYSTEMS = {"paper": "adaptive", "adaptive": "adaptive", "dvl": "dvl", "realistic": "realistic"}
#: The system each plant's bindings are read from.
PLANT_SYSTEMS = {"paper": "paper", "adaptive": "adaptive", "dvl": "dvl", "realistic": "realistic"}


def candidate_system(scenario: Scenario, estimator: str, systems: Path, generated: Path) -> tuple[Path, dict]:
    """The system file for ``scenario`` with ``estimator``, and the parameters it needs
    beyond the scenario's own."""
    if estimator == "ekf":
        system = systems / f"{GUIDANCE_SYSTEMS[scenario.guidance]}.ssd"
        return system, system_plant_parameters(PLANT_SYSTEMS[scenario.plant], systems)
    if estimator != "adaptive":
        raise ConfigurationError(f"estimator {estimator!r}: expected one of {', '.join(ESTIMATORS)}")
    base = systems / f"{ADAPTIVE_SYSTEMS[scenario.plant]}.ssd"
    if scenario.guidance == "circle":
        return base, {}
    return _with_guidance(base, systems / f"{GUIDANCE_SYSTEMS[scenario.guidance]}.ssd", generated), {}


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
