"""The circular path of the paper's scenario (IV.B), free of FMI.

The desired position runs north -> east -> south -> west on a horizontal
circle about the origin (clockwise seen from above, looking down +z); the
desired heading is tangent to it, roll and pitch are zero.  Pose, rate and acceleration are analytic functions
of time, given in the NED world frame.  The guidance FMU (circle_fmu.py)
publishes them; tests and other tools evaluate them directly.
"""
from __future__ import annotations

import math

import numpy as np

from ..common.kinematics import wrap_angle


def circle_reference(time: float, radius: float, depth: float, period: float,
                     phase: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pose, rate and acceleration of the circle at ``time`` (world frame)."""
    omega = 2.0 * math.pi / period
    angle = omega * time + phase
    c, s = math.cos(angle), math.sin(angle)
    pose = np.array([radius * c, radius * s, depth, 0.0, 0.0, wrap_angle(angle + math.pi / 2)])
    rate = np.array([-radius * omega * s, radius * omega * c, 0.0, 0.0, 0.0, omega])
    acceleration = np.array([-radius * omega ** 2 * c, -radius * omega ** 2 * s, 0.0, 0.0, 0.0, 0.0])
    return pose, rate, acceleration
