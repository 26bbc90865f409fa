"""The systems whose sensors are FMUs of their own (fmus/sensor/): the plant provides only
the minimal plant contract (motor forces in, true state out; orchestration/systems/
plant_contract.py) and each sensor reads its part of the true state.  A system here is
the plant, a sensor suite and the adaptive EKF; adding, removing or replacing a sensor
is one part and its two links, and never touches the plant.

Sensor sets (docs/observability.md tabulates what each observes, computed by
orchestration/studies/observability.py):

* ``adaptive.ssd``: gyro, compass, tilt, pressure depth; paper physics; preset 0.
  Unobservable: north and east, surge and sway velocity, the current, and heading apart
  from the compass bias.
* ``dvl.ssd``: the same plus a DVL; preset 1.  Unobservable: north and east, and heading
  apart from the compass bias; the current is observable.
* ``realistic.ssd``: the DVL set at the realistic levels (rates, biases, dropouts, lock
  loss), every plant effect of plant_effects.REALISTIC and a 0.1 m/s current; preset 2.
  Observable as dvl.ssd.
* ``usbl.ssd``: the realistic plant in a 0.2 m/s current, no DVL, a USBL at 1 Hz with a
  1 s latency and 5 % multipath outliers; preset 2.  Every state observable (surge and
  sway velocity weakly).
* ``lbl.ssd``: as usbl.ssd with four LBL beacons in place of the USBL.  Every state
  observable (surge and sway velocity weakly).
"""
from __future__ import annotations

import math

from subjugator.fmus.common.plant_effects import REALISTIC
from subjugator.fmus.common.sensor_models import BEACON_COUNT
from subjugator.fmus.common.vehicle import MOTOR_NAMES, STATE_NAMES

from .definition import Link, Part

#: The plant parameters that describe its own sensors (not read in these systems).
PLANT_SENSOR_PREFIXES = ("period_", "dropout_", "gyro_", "compass_", "dvl")
#: The realistic vehicle and environment: REALISTIC without the plant's sensor effects.
REALISTIC_VEHICLE = {name: value for name, (value, _) in REALISTIC.items()
                     if not name.startswith(PLANT_SENSOR_PREFIXES)}

#: Each sensor FMU: (component name, model identifier, true states read, outputs to the estimator).
SENSORS = {
    "gyro": ("SubjugatorGyro", ("p", "q", "r"), ("p_meas", "q_meas", "r_meas", "count_gyro")),
    "compass": ("SubjugatorCompass", ("yaw",), ("yaw_meas", "count_compass")),
    "tilt": ("SubjugatorTilt", ("roll", "pitch"), ("roll_meas", "pitch_meas", "count_tilt")),
    "depth": ("SubjugatorDepth", ("z",), ("z_meas", "count_depth")),
    "dvl": ("SubjugatorDVL", ("u", "v", "w", "z"), ("dvl_u", "dvl_v", "dvl_w", "dvl_valid", "count_dvl")),
    "usbl": ("SubjugatorUSBL", ("x", "y", "z"),
             ("usbl_range", "usbl_bearing", "usbl_elevation", "usbl_time", "count_usbl")),
    "lbl": ("SubjugatorLBL", ("x", "y", "z"),
            tuple(f"lbl_range_{k}" for k in range(1, BEACON_COUNT + 1)) + ("lbl_time",)
            + tuple(f"lbl_valid_{k}" for k in range(1, BEACON_COUNT + 1)) + ("count_lbl",)),
    "gps": ("SubjugatorGPS", ("x", "y", "z"), ("gps_north", "gps_east", "gps_time", "count_gps")),
}

#: Sensor parameters of the paper-physics sets: the paper plant's noise, every sample at the
#: step for the attitude sensors, no bias (adaptive.ssd's and dvl.ssd's filters model none).
IDEAL_ATTITUDE = {"gyro": {"bias_std": 0.0, "bias_walk_density": 0.0},
                  "compass": {"period": 0.0, "bias_std": 0.0, "bias_walk_density": 0.0},
                  "tilt": {"period": 0.0}}
#: The DVL of dvl.ssd: 5 Hz, 0.01 m/s, never losing lock (the plant-internal DVL's defaults).
IDEAL_DVL = {"lock_loss_rate": 0.0, "dropout": 0.0}
#: The realistic levels (plant_effects.REALISTIC's sensor rows, each with its source there).
REALISTIC_SENSORS = {
    "gyro": {"period": REALISTIC["period_gyro"][0], "dropout": REALISTIC["dropout_gyro"][0],
             "bias_std": REALISTIC["gyro_bias_std"][0], "bias_walk_density": REALISTIC["gyro_bias_walk_density"][0]},
    "compass": {"period": REALISTIC["period_compass"][0], "dropout": REALISTIC["dropout_compass"][0],
                "bias_std": REALISTIC["compass_bias_std"][0],
                "bias_walk_density": REALISTIC["compass_bias_walk_density"][0]},
    "tilt": {"period": REALISTIC["period_tilt"][0], "dropout": REALISTIC["dropout_tilt"][0]},
    "depth": {"period": REALISTIC["period_depth"][0], "dropout": REALISTIC["dropout_depth"][0]},
    "dvl": {"period": REALISTIC["dvl_period"][0], "noise_std": REALISTIC["dvl_std"][0],
            "dropout": REALISTIC["dropout_dvl"][0], "lock_loss_rate": REALISTIC["dvl_lock_loss_rate"][0],
            "outage_mean": REALISTIC["dvl_outage_mean"][0]},
    "usbl": {"period": 1.0, "latency": 1.0, "outlier_rate": 0.05},
    "lbl": {"period": 1.0, "beacons": BEACON_COUNT},
}
#: The attitude and depth sensors every set has (no heave sensor: depth is measured, its
#: rate is the filter's to estimate).
BASE_SET = ("gyro", "compass", "tilt", "depth")


def current(speed: float, setting_deg: float = 30.0) -> dict[str, float]:
    """A constant current of ``speed`` m/s setting ``setting_deg`` east of north (NED)."""
    angle = math.radians(setting_deg)
    return {"current_north": speed * math.cos(angle), "current_east": speed * math.sin(angle), "current_down": 0.0}


def sensor_parts(names: tuple[str, ...], levels: dict[str, dict], seed: int = 0) -> tuple[Part, ...]:
    """The sensor components ``names``, each with ``levels[name]`` and its seed."""
    return tuple(Part(name, SENSORS[name][0], {**levels.get(name, {}), "seed": seed}) for name in names)


def sensor_links(names: tuple[str, ...]) -> tuple[Link, ...]:
    """plant -> sensor (the true states it reads) and sensor -> estimator (its outputs)."""
    return tuple(link for name in names for link in (Link("plant", name, SENSORS[name][1]),
                                                     Link(name, "estimator", SENSORS[name][2])))


def sensor_loop(reference: tuple[str, ...], names: tuple[str, ...]) -> tuple[Link, ...]:
    """Figure 3 with the sensors as blocks: guidance -> controller -> plant -> sensors ->
    estimator -> controller, and the motor forces to the estimator."""
    return ((Link("guidance", "controller", reference), Link("estimator", "controller", STATE_NAMES),
             Link("controller", "plant", MOTOR_NAMES)) + sensor_links(names)
            + (Link("controller", "estimator", MOTOR_NAMES),))


def estimator_switches(names: tuple[str, ...]) -> dict[str, int]:
    """``fuse_<group>`` 0 for each eq 35 sensor group the set has no sensor for."""
    have = {"gyro", "compass", "tilt", "depth"} & set(names)
    return {f"fuse_{g}": int(g in have) for g in ("heave", "gyro", "depth", "tilt", "compass")}
