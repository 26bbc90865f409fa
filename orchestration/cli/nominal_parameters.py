"""``run --parameters FILE.ssv``: the controller's and the estimator's nominal vehicle model
from a parameter values file (what ``subjugator identify`` writes).

Each value whose name is one of the vehicle model's FMU parameters (vehicle.parameter_table:
mass, inertia, added mass, drag, lever arms, thrust limit) is bound in every model-carrying
component of the system (``controller``, ``estimator``) that declares it; the plant keeps
its own (the truth).  What the file holds beyond that model (linear damping, trim, the
thruster lag: effects the paper's model has not) is named in a notice.  ``--set`` wins
over the file.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

from fmpy import read_model_description

from subjugator.engine.cosimulation import component_fmu
from subjugator.fmus.common.vehicle import parameter_table
from subjugator.project_fmus import project_fmus
from subjugator.ssp.model import SystemStructure
from subjugator.ssp.parameter_values import read_ssv

#: The components that carry the nominal model.
MODEL_COMPONENTS = ("controller", "estimator")


def nominal_overrides(path: Path, system: SystemStructure,
                      replacements: Mapping[str, Path]) -> tuple[dict[str, str], list[str]]:
    """(component.variable -> value text, notices) of the file's vehicle parameters."""
    model_names = {row.name for row in parameter_table()}
    values = read_ssv(path)
    components = {c.name: c for c in system.components}
    overrides: dict[str, str] = {}
    applied: set[str] = set()
    for name in MODEL_COMPONENTS:
        if name not in components:
            continue
        source = replacements.get(name) or component_fmu(system, components[name], project_fmus())[0]
        declared = {v.name for v in read_model_description(str(source), validate=False).modelVariables
                    if v.causality == "parameter"}
        for item in values:
            if item.name in model_names and item.name in declared:
                overrides[f"{name}.{item.name}"] = repr(item.value)
                applied.add(item.name)
    notices = []
    if not applied:
        notices.append(f"--parameters {path}: no vehicle model parameter of the file is declared by "
                       f"{' or '.join(MODEL_COMPONENTS)}; nothing applied")
    rest = [item.name for item in values if item.name not in applied]
    if rest:
        notices.append(f"--parameters {path}: not in the controller's and estimator's model, not applied: "
                       + ", ".join(rest))
    return overrides, notices
