"""The systems of issue 12: the loop on a vehicle that is not its filter's model.

* ``systems/adaptive.ssd``: Figure 3 with SubjugatorAdaptiveEKF (preset 0, no DVL) in
  place of the paper's EKF, the plant's sample counters connected;
* ``systems/dvl.ssd``: the same with the plant's DVL on and connected (preset 1);
* ``systems/realistic.ssd``: every plant effect on at the plausible levels of
  ``fmus.common.plant_effects.REALISTIC`` plus a 0.1 m/s current, DVL, preset 2.

Every estimator starts from the plant's initial state plus ``INITIAL_OFFSET`` (its
``initial_offset_*`` parameters), so that it is seen converging.  systems/paper.ssd is
not touched.  Written with the other system files by ``subjugator systems``.
"""
from __future__ import annotations

import math

from fmus.common.measurement import MEASUREMENT_NAMES
from fmus.common.plant_effects import COUNTER_NAMES, DVL_NAMES, EFFECT_OUTPUTS, REALISTIC
from fmus.common.reference import REFERENCE_ACCELERATION, REFERENCE_POSE, REFERENCE_RATE
from fmus.common.scenario import STEP_SIZE, STOP_TIME
from fmus.common.vehicle import MOTOR_NAMES, STATE_NAMES

from orchestration.ssp import Component, Connection, Connector, SystemStructure

ESTIMATOR = "SubjugatorAdaptiveEKF"

#: Initial estimate minus truth (the twelve states of eq 2, SI): velocities 5 mm/s,
#: rates 2 mrad/s, north/east 3 cm (the vehicle starts at a surveyed mark), depth 5 cm,
#: roll/pitch 0.6 deg, heading 1.1 deg; each inside the estimator's 1-sigma P0 (the
#: issue-12 prototype's acceptance runs, .wip/issue12-realism-prototype/cases.py).
INITIAL_OFFSET = (0.005, -0.005, 0.005, 0.002, -0.002, 0.002, 0.03, -0.03, 0.05, 0.01, -0.01, 0.02)
#: The realistic current: 0.1 m/s (issue 12) setting 30 deg east of north (NED, m/s).
REALISTIC_CURRENT = (0.1 * math.cos(math.radians(30.0)), 0.1 * math.sin(math.radians(30.0)), 0.0)
#: Presets of SubjugatorAdaptiveEKF (fmus/estimator/adaptive_kalman.py PRESETS).
PRESET = {"adaptive": 0, "dvl": 1, "realistic": 2}
SENSOR_COUNTERS = tuple(c for c in COUNTER_NAMES if c != "count_dvl")


def _connectors(model_identifier: str) -> list[Connector]:
    from orchestration.ssp.project_systems import _connectors as connectors
    return connectors(model_identifier)


def _link(source: str, target: str, names) -> list[Connection]:
    return [Connection(source, n, target, n) for n in names]


def _typed(value) -> tuple[str, object]:
    return ("Integer", int(value)) if isinstance(value, int) else ("Real", float(value))


def realism_system(kind: str) -> SystemStructure:
    """adaptive, dvl or realistic (module docstring)."""
    from orchestration.ssp.project_systems import LIBCOSIM_WORKER_THREADS, SCENARIO_PARAMETERS
    dvl = kind in ("dvl", "realistic")
    plant_parameters = dict(SCENARIO_PARAMETERS["plant"])
    if dvl:
        plant_parameters["dvl"] = ("Integer", 1)
    if kind == "realistic":
        plant_parameters.update({name: _typed(value) for name, (value, _) in REALISTIC.items()})
        plant_parameters.update({f"current_{a}": ("Real", c)
                                 for a, c in zip(("north", "east", "down"), REALISTIC_CURRENT)})
    estimator_parameters = {"preset": ("Integer", PRESET[kind])}
    estimator_parameters.update({f"initial_offset_{n}": ("Real", o) for n, o in zip(STATE_NAMES, INITIAL_OFFSET)})
    components = [
        Component("guidance", "../build/fmus/SubjugatorGuidance.fmu", _connectors("SubjugatorGuidance"),
                  dict(SCENARIO_PARAMETERS["guidance"])),
        Component("controller", "../build/fmus/SubjugatorSMC.fmu", _connectors("SubjugatorSMC")),
        Component("plant", "../build/fmus/SubjugatorPlant.fmu", _connectors("SubjugatorPlant"), plant_parameters),
        Component("estimator", f"../build/fmus/{ESTIMATOR}.fmu", _connectors(ESTIMATOR), estimator_parameters),
    ]
    sensors = MEASUREMENT_NAMES + SENSOR_COUNTERS + ((DVL_NAMES + ("dvl_valid", "count_dvl")) if dvl else ())
    reference = REFERENCE_POSE + REFERENCE_RATE + REFERENCE_ACCELERATION
    connections = (_link("guidance", "controller", reference)
                   + _link("estimator", "controller", STATE_NAMES)
                   + _link("controller", "plant", MOTOR_NAMES)
                   + _link("plant", "estimator", sensors)
                   + _link("controller", "estimator", MOTOR_NAMES))
    assert all(n in EFFECT_OUTPUTS for n in SENSOR_COUNTERS + DVL_NAMES)
    return SystemStructure(f"subjugator_{kind}", components, connections, 0.0, STOP_TIME, STEP_SIZE,
                           worker_threads=LIBCOSIM_WORKER_THREADS)


REALISM_SYSTEMS = ("adaptive", "dvl", "realistic")
