"""Guidance FMU: the circular path of the paper's scenario (IV.B; path: circle_path.py).

It outputs the desired pose, its rate and its acceleration, for the
controller, at the start time and at the end of every communication step.
"""
from __future__ import annotations

from ..common.fmi_slave import SubjugatorSlave
from ..common.reference import (ACCELERATION_UNITS, POSE_MEANINGS, POSE_UNITS, RATE_UNITS,
                                REFERENCE_ACCELERATION, REFERENCE_POSE, REFERENCE_RATE)
from ..common.scenario import CIRCLE_DEPTH, CIRCLE_PERIOD, CIRCLE_RADIUS, PAPER_EXPERIMENT
from .circle_path import circle_reference


class SubjugatorGuidance(SubjugatorSlave):
    """Reference path: the desired pose, its rate and its acceleration."""

    component = "guidance"
    description = "Circular reference path of the Subjugator paper (IV.B), heading tangent to the path."
    default_experiment = PAPER_EXPERIMENT

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.shape = self.declare(
            "parameter", ["radius", "period"], [CIRCLE_RADIUS, CIRCLE_PERIOD], ["m", "s"],
            ["radius of the circle (paper: 12 m diameter)",
             "time for one lap (three laps in 300 s)"], minimum=0.0, exclusive=True)
        self.placement = self.declare(
            "parameter", ["depth", "phase"], [CIRCLE_DEPTH, 0.0], ["m", "rad"],
            ["depth of the circle (NED z; paper: 4 m)",
             "angle on the circle, from north, at t = 0"])
        # Pose, rate and acceleration as one block of 18 outputs, in that order: one
        # store write a step.
        self.reference = self.declare(
            "output", REFERENCE_POSE + REFERENCE_RATE + REFERENCE_ACCELERATION, [None] * 18,
            POSE_UNITS + RATE_UNITS + ACCELERATION_UNITS,
            [f"desired {m}" for m in POSE_MEANINGS]
            + [f"time derivative of the desired {m}" for m in POSE_MEANINGS]
            + [f"second time derivative of the desired {m}" for m in POSE_MEANINGS])
        self.start_time = 0.0

    def setup_experiment(self, start_time: float, stop_time, tolerance) -> None:
        self.start_time = start_time

    def setup(self) -> None:
        # Python floats, not numpy's: the path's arithmetic on them takes half the time
        self.radius, self.period = self.shape.get_floats()
        self.depth, self.phase = self.placement.get_floats()
        self._publish(self.start_time)

    def step(self, current_time: float, step_size: float) -> None:
        self._publish(current_time + step_size)

    def _publish(self, time: float) -> None:
        pose, rate, acceleration = circle_reference(time, self.radius, self.depth,
                                                    self.period, self.phase)
        self.reference.set_floats([*pose, *rate, *acceleration])      # Python floats, 18 of them
