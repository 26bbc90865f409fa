"""The circular path of the paper's scenario (IV.B), free of FMI.

The desired position runs north -> east -> south -> west on a horizontal
circle about the origin (clockwise seen from above, looking down +z); the
desired heading is tangent to it, roll and pitch are zero.  Pose, rate and acceleration are analytic functions
of time, given in the NED world frame.  The guidance FMU (circle_fmu.py)
publishes them; tests and other tools evaluate them directly.  They are
tuples of Python floats, which the FMU stores as they are (np.asarray them
for array arithmetic): a step then builds no numpy array.
"""
from __future__ import annotations

import math

from ..common.kinematics import wrap_angle

Vector6 = tuple[float, float, float, float, float, float]


def circle_reference(time: float, radius: float, depth: float, period: float,
                     phase: float = 0.0) -> tuple[Vector6, Vector6, Vector6]:
    """Pose, rate and acceleration of the circle at ``time`` (world frame)."""
    omega = 2.0 * math.pi / period
    angle = omega * time + phase
    c, s = math.cos(angle), math.sin(angle)
    pose = (radius * c, radius * s, depth, 0.0, 0.0, wrap_angle(angle + math.pi / 2))
    rate = (-radius * omega * s, radius * omega * c, 0.0, 0.0, 0.0, omega)
    acceleration = (-radius * omega ** 2 * c, -radius * omega ** 2 * s, 0.0, 0.0, 0.0, 0.0)
    return pose, rate, acceleration
