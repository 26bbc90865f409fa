"""What Subjugator measures (paper III.C) and how well: eq 35 with linear h.

"Subjugator has the capability to measure all states except velocity and
position in the x and y direction."  Of the body velocities that leaves w
(heave) and the rates p q r; of the pose, z and the three angles.
"""
from __future__ import annotations

import math

import numpy as np

from .vehicle import STATE_NAMES

MEASURED_STATES = ("w", "p", "q", "r", "z", "roll", "pitch", "yaw")
MEASURED_INDEX = np.array([STATE_NAMES.index(n) for n in MEASURED_STATES])
MEASUREMENT_NAMES = tuple(f"{n}_meas" for n in MEASURED_STATES)
MEASUREMENT_UNITS = ("m/s", "rad/s", "rad/s", "rad/s", "m", "rad", "rad", "rad")

#: Default standard deviation of each measurement, in its own unit.  These
#: are no better than the sensors of a student AUV: a pressure depth sensor
#: (0.02 m), a MEMS gyro (0.005 rad/s), a tilt sensor (0.5 deg), and a
#: compass disturbed by the motors' fields (1 deg, paper I).  The heave
#: measurement is the body-frame heave velocity w itself plus white noise
#: (0.02 m/s), as paper III.C has it measured: an idealised sensor, not a
#: model of one.  (A pressure sensor's derivative would be the NED depth rate
#: z_dot = -u sin(theta) + v cos(theta) sin(phi) + w cos(theta) cos(phi), not w.)
NOISE_STD = {
    "w": 0.02, "p": 0.005, "q": 0.005, "r": 0.005, "z": 0.02,
    "roll": math.radians(0.5), "pitch": math.radians(0.5), "yaw": math.radians(1.0),
}

#: Indices, within the measurement vector, of the angles (their residuals wrap).
ANGLE_MEASUREMENTS = np.array([MEASURED_STATES.index(n) for n in ("roll", "pitch", "yaw")])

#: Sensor groups: the positions of each in the measurement vector [w p q r z roll pitch yaw].
#: A group samples its measurements together (the plant gives each group a period and a
#: dropout probability, fmus/common/plant_effects.py).
SENSOR_GROUPS = {"heave": (0,), "gyro": (1, 2, 3), "depth": (4,), "tilt": (5, 6), "compass": (7,)}
#: Every group with a sample counter: the sensor groups, then the DVL.
GROUP_NAMES = tuple(SENSOR_GROUPS) + ("dvl",)
#: The sample counters (plant outputs, estimator inputs): samples of each group since initialisation.
COUNTER_NAMES = tuple(f"count_{g}" for g in GROUP_NAMES)
#: The DVL's velocity over ground, body frame (plant outputs, estimator inputs).
DVL_NAMES = ("dvl_u", "dvl_v", "dvl_w")


def selection_matrix() -> np.ndarray:
    """H of eq 39: h(x) = H x picks the measured states, so h is linear."""
    h = np.zeros((len(MEASURED_STATES), len(STATE_NAMES)))
    h[np.arange(len(MEASURED_STATES)), MEASURED_INDEX] = 1.0
    return h
