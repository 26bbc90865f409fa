"""The controller role's interface, shared by every controller FMU.

Any controller (sliding mode, PD, the hardware-in-the-loop proxy, a third
party's) takes the reference and the fed-back state and returns the six
motor forces and a sliding variable s, so that one can replace another by
changing only the component's source in the system file.
"""
from __future__ import annotations

from .reference import (ACCELERATION_UNITS, POSE_MEANINGS, POSE_UNITS, RATE_UNITS,
                        REFERENCE_ACCELERATION, REFERENCE_POSE, REFERENCE_RATE)
from .fmi_slave import Block, SubjugatorSlave
from .vehicle import DOF, MOTOR_MEANINGS, MOTOR_NAMES, STATE_MEANINGS, STATE_NAMES, STATE_UNITS

SURFACE_NAMES = tuple(f"s_{d}" for d in DOF)
SURFACE_UNITS = ("m/s",) * 3 + ("rad/s",) * 3


class ControllerPorts:
    """The blocks of one controller instance, declared in the contract's order."""

    def __init__(self, slave: SubjugatorSlave) -> None:
        self.pose_reference: Block = slave.declare(
            "input", REFERENCE_POSE, [0.0] * 6, POSE_UNITS, [f"desired {m}" for m in POSE_MEANINGS])
        self.rate_reference: Block = slave.declare(
            "input", REFERENCE_RATE, [0.0] * 6, RATE_UNITS,
            [f"time derivative of the desired {m}" for m in POSE_MEANINGS])
        self.acceleration_reference: Block = slave.declare(
            "input", REFERENCE_ACCELERATION, [0.0] * 6, ACCELERATION_UNITS,
            [f"second time derivative of the desired {m}" for m in POSE_MEANINGS])
        self.state: Block = slave.declare(
            "input", STATE_NAMES, [0.0] * 12, STATE_UNITS,
            [f"fed-back {m} (estimated or true)" for m in STATE_MEANINGS])
        self.forces: Block = slave.declare(
            "output", MOTOR_NAMES, [None] * 6, "N",
            [f"force commanded to the {m} (eq 15), saturated" for m in MOTOR_MEANINGS])
        self.surface: Block = slave.declare(
            "output", SURFACE_NAMES, [None] * 6, SURFACE_UNITS,
            [f"sliding variable s in {d} (eq 19, body frame)" for d in DOF])
