"""The project's systems, one definition each; ``subjugator systems`` writes them all
to systems/ (.builder) and a test checks that the committed files match.

* ``paper.ssd``: Figure 3, guidance -> controller -> plant -> estimator -> controller,
  on the scenario of paper IV.B, with the paper's vehicle as printed (``PAPER_VEHICLE``;
  every other system has the FMUs' physical default, fmus/common/vehicle_constraints.py);
* ``truth_feedback.ssd``: the controller fed the plant's true state, no estimator: it
  isolates the controller and shows the swap mechanism;
* ``square.ssd``, ``station_keeping.ssd``, ``steps.ssd``, ``survey.ssd``: Figure 3 with
  the mission guidance (fmus/guidance/mission_fmu.py) flying a mission of
  fmus/guidance/mission.py EXAMPLES, bound as its inline JSON so that the file says
  what it flies;
* ``los_survey.ssd``: the survey's lawnmower flown by path following instead, integral
  LOS guidance (fmus/guidance/los_fmu.py) fed back the estimated position;
* ``adaptive.ssd``, ``dvl.ssd``, ``realistic.ssd``, ``usbl.ssd``, ``lbl.ssd``: the loop on
  a vehicle that is not its filter's model, SubjugatorAdaptiveEKF in place of the paper's
  EKF, the sensors FMUs of their own reading the plant's true state
  (orchestration/systems/sensor_systems.py says which sensors each has and what they
  observe): no DVL (preset 0); a DVL (preset 1); every plant effect at the plausible
  levels of ``subjugator.fmus.common.plant_effects.REALISTIC`` plus a 0.1 m/s current, DVL, preset 2;
  ``realistic_faults.ssd`` is realistic.ssd with the thruster-fault block
  (fmus/plant/fault_fmu.py) between controller and plant, ``realistic_fdi.ssd`` that with
  the thruster monitor and the SMC's QP allocation within its effectiveness estimates;
  a USBL or four LBL beacons in place of the DVL in a 0.2 m/s current, preset 2.  Each plant
  has the unmodelled forces and moments of ``subjugator.fmus.common.plant_effects.PROCESS_NOISE``.
  Each estimator starts from the plant's initial state plus ``INITIAL_OFFSET``.

A new system is one more SystemDefinition in ``SYSTEMS``.
"""
from __future__ import annotations

import json
import math

from subjugator.fmus.common.controller_interface import EFFECTIVENESS_NAMES
from subjugator.fmus.common.measurement import MEASUREMENT_NAMES
from subjugator.fmus.common.plant_effects import COUNTER_NAMES, DVL_NAMES, EFFECT_OUTPUTS, PROCESS_NOISE, REALISTIC
from subjugator.fmus.common.reference import REFERENCE_ACCELERATION, REFERENCE_POSE, REFERENCE_RATE
from subjugator.fmus.common.scenario import CIRCLE_DEPTH, CIRCLE_PERIOD, CIRCLE_RADIUS, STOP_TIME
from subjugator.fmus.common.vehicle import MOTOR_NAMES, NOMINAL, PAPER_PRINTED, STATE_NAMES, parameter_values
from subjugator.fmus.guidance.mission import EXAMPLES
from subjugator.catalog import DEFAULT_FMUS

from .definition import Link, Part, SystemDefinition
from .sensor_systems import (BASE_SET, IDEAL_ATTITUDE, IDEAL_DVL, REALISTIC_SENSORS, REALISTIC_VEHICLE, current,
                             estimator_switches, sensor_loop, sensor_parts)

# ------------------------------------------------------------------ Figure 3
#: The scenario of paper IV.B, bound in the system file (the FMUs' defaults agree).
CIRCLE = {"radius": CIRCLE_RADIUS, "depth": CIRCLE_DEPTH, "period": CIRCLE_PERIOD}
PLANT_SCENARIO = {"hydro_scale": 1.0, "seed": 0}

#: The vehicle parameters whose printed values (vehicle.PAPER_PRINTED) differ from the
#: FMUs' physical defaults: paper.ssd binds them in every component that carries the
#: model, so that the paper's run is the paper's vehicle, as printed.
PAPER_VEHICLE = {name: value for name, value in parameter_values(PAPER_PRINTED).items()
                 if value != parameter_values(NOMINAL)[name]}

GUIDANCE = Part("guidance", DEFAULT_FMUS["guidance"], CIRCLE)
#: The SMC's inputs of the motors' effectiveness (the thruster monitor's outputs): declared
#: only in the system that connects them (realistic_fdi.ssd).
CONTROLLER = Part("controller", DEFAULT_FMUS["controller"], undeclared=frozenset(EFFECTIVENESS_NAMES))
#: The plant without effect outputs (DVL, counters, truth of the effects), as in the
#: paper's Figure 3 file.
PAPER_PLANT = Part("plant", DEFAULT_FMUS["plant"], PLANT_SCENARIO, frozenset(EFFECT_OUTPUTS))
#: The paper's EKF without its sample-counter inputs: Figure 3 connects none (each step a
#: new sample of every sensor), so its files do not declare them.
ESTIMATOR = Part("estimator", DEFAULT_FMUS["estimator"], undeclared=frozenset(COUNTER_NAMES))

REFERENCE = REFERENCE_POSE + REFERENCE_RATE + REFERENCE_ACCELERATION


def figure_3(sensors: tuple[str, ...] = MEASUREMENT_NAMES) -> tuple[Link, ...]:
    """Figure 3's connections, the estimator reading ``sensors`` of the plant."""
    return (Link("guidance", "controller", REFERENCE), Link("estimator", "controller", STATE_NAMES),
            Link("controller", "plant", MOTOR_NAMES), Link("plant", "estimator", sensors),
            Link("controller", "estimator", MOTOR_NAMES))


def mission_guidance(example: str) -> Part:
    """The mission guidance flying EXAMPLES[example], bound as its inline JSON."""
    return Part("guidance", "SubjugatorMission", {"mission": json.dumps(EXAMPLES[example], separators=(", ", ": "))})


# ---------------------------------------------------------------- realism parts
#: Initial estimate minus truth (the twelve states of eq 2, SI): velocities 5 mm/s,
#: rates 2 mrad/s, north/east 3 cm (the vehicle starts at a surveyed mark), depth 5 cm,
#: roll/pitch 0.6 deg, heading 1.1 deg; each inside the estimator's 1-sigma P0, so that
#: the estimate is seen converging.
INITIAL_OFFSET = (0.005, -0.005, 0.005, 0.002, -0.002, 0.002, 0.03, -0.03, 0.05, 0.01, -0.01, 0.02)
#: The realistic current: 0.1 m/s setting 30 deg east of north (NED, m/s).
REALISTIC_CURRENT = (0.1 * math.cos(math.radians(30.0)), 0.1 * math.sin(math.radians(30.0)), 0.0)
#: The plants of the adaptive-estimator systems: unmodelled forces and moments
#: (plant_effects.PROCESS_NOISE, the Gauss-Markov disturbance each preset's Q derives from).
ADAPTIVE_PLANT = {**PLANT_SCENARIO, **PROCESS_NOISE}


def plant(parameters: dict) -> Part:
    """The plant declaring every output, effects included."""
    return Part("plant", DEFAULT_FMUS["plant"], parameters)


def adaptive_estimator(preset: int, sensors: tuple[str, ...], settings: dict | None = None) -> Part:
    """SubjugatorAdaptiveEKF in ``preset`` (fmus/estimator/adaptive_presets.py PRESETS),
    started off the truth by INITIAL_OFFSET, fusing the groups ``sensors`` provide, with
    ``settings`` (its other parameters) bound."""
    offsets = {f"initial_offset_{n}": o for n, o in zip(STATE_NAMES, INITIAL_OFFSET)}
    return Part("estimator", "SubjugatorAdaptiveEKF",
                {"preset": preset, **estimator_switches(sensors), **offsets, **(settings or {})})


def sensor_system(file: str, name: str, plant_parameters: dict, sensors: tuple[str, ...], levels: dict,
                  preset: int, estimator_settings: dict | None = None) -> SystemDefinition:
    """The circle flown by ``plant_parameters``' plant with the sensor FMUs ``sensors``."""
    return SystemDefinition(
        file=file, name=name,
        parts=(GUIDANCE, CONTROLLER, plant(plant_parameters), *sensor_parts(sensors, levels),
               adaptive_estimator(preset, sensors, estimator_settings)),
        links=sensor_loop(REFERENCE, sensors), stop_time=STOP_TIME)


# ------------------------------------------------------------------ the systems
PAPER = SystemDefinition(
    file="paper.ssd", name="subjugator_paper",
    parts=(GUIDANCE, Part("controller", CONTROLLER.fmu, PAPER_VEHICLE, CONTROLLER.undeclared),
           Part("plant", PAPER_PLANT.fmu, {**PLANT_SCENARIO, **PAPER_VEHICLE}, PAPER_PLANT.undeclared),
           Part("estimator", ESTIMATOR.fmu, PAPER_VEHICLE, ESTIMATOR.undeclared)),
    links=figure_3(), stop_time=STOP_TIME)
TRUTH_FEEDBACK = SystemDefinition(
    file="truth_feedback.ssd", name="subjugator_truth_feedback",
    parts=(GUIDANCE, CONTROLLER, PAPER_PLANT),
    links=(Link("guidance", "controller", REFERENCE), Link("plant", "controller", STATE_NAMES),
           Link("controller", "plant", MOTOR_NAMES)), stop_time=STOP_TIME)

SQUARE = SystemDefinition(
    file="square.ssd", name="subjugator_square",
    parts=(mission_guidance("square"), CONTROLLER, PAPER_PLANT, ESTIMATOR), links=figure_3(), stop_time=300.0)
STATION_KEEPING = SystemDefinition(
    file="station_keeping.ssd", name="subjugator_station_keeping",
    parts=(mission_guidance("station_keeping"), CONTROLLER, PAPER_PLANT, ESTIMATOR), links=figure_3(),
    stop_time=300.0)
DEPTH_STEPS = SystemDefinition(
    file="steps.ssd", name="subjugator_depth_steps",
    parts=(mission_guidance("depth_steps"), CONTROLLER, PAPER_PLANT, ESTIMATOR), links=figure_3(), stop_time=150.0)
SURVEY = SystemDefinition(
    file="survey.ssd", name="subjugator_survey",
    parts=(mission_guidance("lawnmower"), CONTROLLER, PAPER_PLANT, ESTIMATOR), links=figure_3(), stop_time=250.0)

#: The integral LOS gain sigma of los_survey.ssd (fmus/guidance/los.py): 0.5 removes a
#: cross drift's offset within about 30 s at 0.4 m/s and a 2 m lookahead.
LOS_INTEGRAL_GAIN = 0.5
LOS_SURVEY = SystemDefinition(
    file="los_survey.ssd", name="subjugator_los_survey",
    parts=(Part("guidance", "SubjugatorLOS", {"mission": mission_guidance("lawnmower").parameters["mission"],
                                              "los_integral_gain": LOS_INTEGRAL_GAIN}),
           CONTROLLER, PAPER_PLANT, ESTIMATOR),
    links=(*figure_3(), Link("estimator", "guidance", ("x", "y", "z"))), stop_time=250.0)

ADAPTIVE = sensor_system("adaptive.ssd", "subjugator_adaptive", ADAPTIVE_PLANT, BASE_SET, IDEAL_ATTITUDE, 0)
DVL = sensor_system("dvl.ssd", "subjugator_dvl", ADAPTIVE_PLANT, BASE_SET + ("dvl",),
                    {**IDEAL_ATTITUDE, "dvl": IDEAL_DVL}, 1)
REALISTIC_PLANT = {**ADAPTIVE_PLANT, **REALISTIC_VEHICLE,
                   **{f"current_{axis}": c for axis, c in zip(("north", "east", "down"), REALISTIC_CURRENT)}}
REALISTIC_SYSTEM = sensor_system("realistic.ssd", "subjugator_realistic", REALISTIC_PLANT, BASE_SET + ("dvl",),
                                 REALISTIC_SENSORS, 2)
#: realistic.ssd with the thruster-fault block between the controller and the plant (no
#: fault unless one is set: faults.fault_kind, fault_motor, fault_time; fmus/plant/fault_fmu.py).
REALISTIC_FAULTS = SystemDefinition(
    file="realistic_faults.ssd", name="subjugator_realistic_faults",
    parts=(*REALISTIC_SYSTEM.parts, Part("faults", "SubjugatorThrusterFault")),
    links=tuple(link for link in REALISTIC_SYSTEM.links if (link.source, link.target) != ("controller", "plant"))
    + (Link("controller", "faults", MOTOR_NAMES, tuple(f"command_{m}" for m in MOTOR_NAMES)),
       Link("faults", "plant", MOTOR_NAMES)),
    stop_time=REALISTIC_SYSTEM.stop_time)
#: realistic_faults.ssd with the thruster monitor (fmus/estimator/thruster_monitor_fmu.py)
#: fed the estimate, the commands and the gyro's rates (its response test on), and the SMC
#: allocating by the QP within the effectiveness the monitor estimates: detection,
#: isolation and reconfiguration.
REALISTIC_FDI = SystemDefinition(
    file="realistic_fdi.ssd", name="subjugator_realistic_fdi",
    parts=(*(Part(p.name, p.fmu, {**p.parameters, "allocation": 4}) if p.name == "controller" else p
             for p in REALISTIC_FAULTS.parts), Part("monitor", "SubjugatorThrusterMonitor", {"response_test": 1})),
    links=(*REALISTIC_FAULTS.links, Link("estimator", "monitor", STATE_NAMES),
           Link("controller", "monitor", MOTOR_NAMES, tuple(f"command_{m}" for m in MOTOR_NAMES)),
           Link("gyro", "monitor", ("p_meas", "q_meas", "r_meas")),
           Link("monitor", "controller", EFFECTIVENESS_NAMES)),
    stop_time=REALISTIC_SYSTEM.stop_time)
#: The position-aided systems' plant: the realistic vehicle in a 0.2 m/s current.
AIDED_PLANT = {**ADAPTIVE_PLANT, **REALISTIC_VEHICLE, **current(0.2)}
#: usbl.ssd's factor on preset 2's Q: without a DVL its velocities rest on the model, which
#: needs more process noise than with one; chosen by `make tune-adaptive` on the tuning
#: scenario usbl_current_0.1_east (results/tuning/adaptive_usbl/result.json).
USBL_PROCESS_NOISE_SCALE = 2.033
USBL = sensor_system("usbl.ssd", "subjugator_usbl", AIDED_PLANT, BASE_SET + ("usbl",), REALISTIC_SENSORS, 2,
                     {"process_noise_scale": USBL_PROCESS_NOISE_SCALE})
LBL = sensor_system("lbl.ssd", "subjugator_lbl", AIDED_PLANT, BASE_SET + ("lbl",), REALISTIC_SENSORS, 2)

#: Every project system, in the order ``subjugator systems`` writes them.
SYSTEMS: tuple[SystemDefinition, ...] = (PAPER, TRUTH_FEEDBACK, SQUARE, STATION_KEEPING, DEPTH_STEPS, SURVEY,
                                         LOS_SURVEY, ADAPTIVE, DVL, REALISTIC_SYSTEM, REALISTIC_FAULTS,
                                         REALISTIC_FDI, USBL, LBL)
