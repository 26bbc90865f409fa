"""The controller role as FMI variables, and the base of the FMUs that run a control law.

Every controller (sliding mode, PD, the hardware-in-the-loop proxy, a third
party's) takes the reference and the fed-back state and returns the six
motor forces and a sliding variable s (docs/interfaces.md), so that one can
replace another by changing only the component's source in the system file.
:class:`ControllerPorts` declares those variables, in the contract's order,
for every controller FMU.  :class:`ControllerFmu` is what the SMC and PD FMUs
share: the ports, and a law evaluated once at initialisation and at every
step; each subclass declares its parameters and builds its law.  The HIL
proxy, whose law runs on a board, uses the ports only.
"""
from __future__ import annotations

from abc import abstractmethod
from typing import Protocol, Sequence

import numpy as np

from ..common.controller_interface import EFFECTIVENESS_NAMES, SURFACE_NAMES, SURFACE_UNITS
from ..common.fmi_slave import ModelError, SubjugatorSlave
from ..common.fmi_variables import Block
from ..common.reference import (ACCELERATION_UNITS, POSE_MEANINGS, POSE_UNITS, RATE_UNITS,
                                REFERENCE_ACCELERATION, REFERENCE_POSE, REFERENCE_RATE)
from ..common.scenario import PAPER_EXPERIMENT
from ..common.vehicle import DOF, MOTOR_MEANINGS, MOTOR_NAMES, STATE_MEANINGS, STATE_NAMES, STATE_UNITS
from .allocation import DEFAULT_MODE, DESCRIPTION as ALLOCATION_DESCRIPTION, Allocator, check_mode

LINEAR = ("u", "v", "w")


def per_dof(unit_linear: str, unit_angular: str) -> list[str]:
    """One unit per degree of freedom: ``unit_linear`` for u v w, ``unit_angular`` for p q r."""
    return [unit_linear if d in LINEAR else unit_angular for d in DOF]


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
        slave.declare_array_view("thrust", MOTOR_NAMES, "forces commanded to the six thrusters (eq 15), "
                                 "saturated: " + ", ".join(MOTOR_NAMES))
        # The inputs, and the outputs, are each one run of the store: read and written whole.
        self.inputs = slave.joined(self.pose_reference, self.rate_reference, self.acceleration_reference,
                                   self.state)
        self.outputs = slave.joined(self.forces, self.surface)


class ControlLaw(Protocol):
    """What a controller FMU evaluates: motor forces (N) and s for one instant."""

    allocator: Allocator        # its allocation (allocation.py), told the motors' effectiveness

    def compute(self, state: np.ndarray, pose_d: np.ndarray, rate_d: np.ndarray,
                acceleration_d: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def outputs(self, inputs: list[float]) -> list[float]:
        """[f, s] as Python floats, from the 30 inputs [pose_d, rate_d, acceleration_d, state]
        in the contract's order, a list of Python floats (the FMU's step: one call)."""


class ControllerFmu(SubjugatorSlave):
    """A controller FMU whose law runs in the FMU: reference and state in, motor forces and s out."""

    component = "controller"
    initial_outputs_use_inputs = True      # setup() runs the law on the inputs
    default_experiment = PAPER_EXPERIMENT
    default_allocation = DEFAULT_MODE      # the ``allocation`` parameter's start (allocation.py)

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.ports = ControllerPorts(self)      # first: the contract's variables, then the parameters
        self.declare_integer("allocation", self.default_allocation, ALLOCATION_DESCRIPTION)
        self.motor_effectiveness: Block = self.declare(
            "input", EFFECTIVENESS_NAMES, [1.0] * 6, "1",
            [f"(estimated) effectiveness of the {m}, 1 healthy, 0 dead: the QP allocation "
             "(allocation = 4) keeps the motor within it times its limit; the other modes ignore it"
             for m in MOTOR_MEANINGS])

    def allocation_mode(self) -> int:
        """The ``allocation`` parameter, checked (allocation.py lists the values)."""
        try:
            return check_mode(self.allocation)
        except ValueError as error:
            raise ModelError(f"parameter allocation = {self.allocation!r}: {error}") from None

    def declare_gains(self, prefix: str, starts: Sequence[float], units: Sequence[str] | str,
                      meaning: str, exclusive: bool = False) -> Block:
        """One non-negative gain per degree of freedom, ``<prefix>_<dof>``; ``meaning``
        is its description with ``{dof}`` for the degree of freedom."""
        return self.declare("parameter", [f"{prefix}_{d}" for d in DOF], starts, units,
                            [meaning.format(dof=d) for d in DOF], minimum=0.0, exclusive=exclusive)

    @abstractmethod
    def build_law(self) -> ControlLaw:
        """The control law, from the parameter values; raise ModelError if they are unusable."""

    def setup(self) -> None:
        self.law = self.build_law()
        self._compute()

    def step(self, current_time: float, step_size: float) -> None:
        self.law.allocator.set_effectiveness(self.motor_effectiveness.get())
        self._compute()

    def _compute(self) -> None:
        ports = self.ports
        ports.outputs.set_floats(self.law.outputs(ports.inputs.get_floats()))   # pose, rate, acceleration, state
