"""The minimal plant contract: the one thing a plant must provide to fly in the toolkit's
sensor systems (orchestration/systems/sensor_systems.py).

* inputs: the six motor forces ``f_xL`` ... ``f_zB`` (N, eq 15 order; docs/interfaces.md's
  thruster map says what each does);
* outputs: the twelve true states of eq 2, ``u v w p q r`` (body frame, m/s and rad/s)
  and ``x y z roll pitch yaw`` (NED, m and rad);
* optional outputs: the applied (saturated) forces ``applied_f_*`` (N; the thrust metrics
  need them) and the true body accelerations ``u_dot`` ... ``r_dot`` (m/s2, rad/s2; for
  an accelerometer).

Everything a plant measures is a sensor FMU's job; only the paper's Figure 3 systems
(:data:`EQ35_PLANT_SYSTEMS`) read the paper plant's own eq 35 sensors, so that paper.ssd
stays the paper's file.  :func:`contract_problems` checks a system file against this.
"""
from __future__ import annotations

from pathlib import Path

from subjugator.fmus.common.measurement import MEASUREMENT_NAMES
from subjugator.fmus.common.vehicle import DOF, MOTOR_NAMES, STATE_NAMES, STATE_UNITS
from subjugator.ssp import read_ssd

REQUIRED_INPUTS = {name: "N" for name in MOTOR_NAMES}
REQUIRED_OUTPUTS = dict(zip(STATE_NAMES, STATE_UNITS))
OPTIONAL_OUTPUTS = ({f"applied_{m}": "N" for m in MOTOR_NAMES}
                    | {f"{d}_dot": ("m/s2" if d in "uvw" else "rad/s2") for d in DOF})
#: The systems whose estimator reads the paper plant's own sensors (eq 35), as the paper does.
EQ35_PLANT_SYSTEMS = ("paper.ssd", "square.ssd", "station_keeping.ssd", "steps.ssd", "survey.ssd",
                      "los_survey.ssd")


def contract_problems(path: Path, plant: str = "plant") -> list[str]:
    """What the system file at ``path`` asks of its plant beyond the minimal contract, one
    line each (none: it passes).  The plant must declare every required connector with its
    unit; the system may connect only the contract's connectors, and the eq 35
    measurements in the paper's own systems."""
    system = read_ssd(path)
    component = next((c for c in system.components if c.name == plant), None)
    if component is None:
        return [f"{path.name}: no component {plant!r}"]
    declared = {c.name: c for c in component.connectors}
    problems = []
    for kind, required in (("input", REQUIRED_INPUTS), ("output", REQUIRED_OUTPUTS)):
        for name, unit in required.items():
            connector = declared.get(name)
            if connector is None or connector.kind != kind:
                problems.append(f"{path.name}: plant does not declare the {kind} {name}")
            elif connector.unit not in (None, unit):
                problems.append(f"{path.name}: plant {name} has unit {connector.unit}, the contract {unit}")
    allowed = set(REQUIRED_INPUTS) | set(REQUIRED_OUTPUTS) | set(OPTIONAL_OUTPUTS)
    if path.name in EQ35_PLANT_SYSTEMS:
        allowed |= set(MEASUREMENT_NAMES)
    used = {c.start_connector for c in system.connections if c.start_element == plant}
    used |= {c.end_connector for c in system.connections if c.end_element == plant}
    problems += [f"{path.name}: connects plant.{name}, which the minimal plant contract does not provide"
                 for name in sorted(used - allowed)]
    return problems


def contract_lines() -> list[str]:
    """The contract as docs/interfaces.md states it."""
    return [
        "## The minimal plant contract",
        "",
        "The one thing a plant must provide: the six motor forces in and the twelve true states out. "
        "Everything it measures is a sensor FMU's job (the sensor FMUs below read the true state), so a "
        "plant from Modelica, Simulink or another team gets the whole sensor suite.",
        "",
        "- inputs: " + ", ".join(f"`{n}` ({u})" for n, u in REQUIRED_INPUTS.items()) + ";",
        "- outputs: " + ", ".join(f"`{n}` ({u})" for n, u in REQUIRED_OUTPUTS.items())
        + " (u-r body frame, x-yaw NED, eq 2);",
        "- optional outputs: " + ", ".join(f"`{n}` ({u})" for n, u in OPTIONAL_OUTPUTS.items())
        + " (the applied forces after saturation, for the thrust metrics; the true body accelerations).",
        "",
        "Every shipped system passes the contract check (`orchestration/systems/plant_contract.py`, "
        "`tests/system/test_plant_contract.py`): it connects nothing else of its plant, except "
        + ", ".join(f"`{s}`" for s in EQ35_PLANT_SYSTEMS) + ", whose estimator reads the paper plant's own "
        "eq 35 measurements (`*_meas`), as the paper's Figure 3 does. "
        "`tests/minimal_plant/minimal_plant.py` is a plant written to this contract only (another model: "
        "linear plus quadratic drag, a full added-mass matrix, Coriolis on or off), flown in every sensor "
        "system with `--replace plant=`.",
        "",
    ]
