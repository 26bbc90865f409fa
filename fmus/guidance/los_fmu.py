"""Guidance FMU: line-of-sight path following (LOS, or integral LOS) along a mission's
waypoints (law: los.py), fed back the vehicle's position.

Unlike SubjugatorGuidance and SubjugatorMission it has inputs: the fed-back x, y and
z (the estimator's, or the plant's true state), named as the state is, so a system
connects them by name.  Its outputs are the guidance contract's 18 (docs/interfaces.md)
and the cross-track error and the LOS integral, for the record.  The mission is the
String parameter ``mission`` as SubjugatorMission reads it (mission_fmu.py: inline
JSON, a shipped name or a file), of kind ``waypoints`` or ``lawnmower``; the path
starts at the mission's ``start``.
"""
from __future__ import annotations

import numpy as np

from ..common.fmi_slave import ModelError, SubjugatorSlave
from ..common.reference import declare_reference_outputs
from ..common.scenario import PAPER_EXPERIMENT
from .los import ACCEPTANCE, INTEGRAL_GAIN, LOOKAHEAD, LineOfSight, LosGains
from .mission import EXAMPLES, MissionError, quoted_mission, read_mission, waypoints_of

#: The mission a fresh FMU flies: the shipped lawnmower survey.
DEFAULT_MISSION = "lawnmower"
#: The fed-back position the law reads (the state's names, docs/interfaces.md).
POSITION = ("x", "y", "z")


class SubjugatorLOS(SubjugatorSlave):
    """Reference from LOS or ILOS path following: the desired pose, rate and acceleration."""

    component = "guidance"
    description = ("Line-of-sight path following for Subjugator (lookahead LOS, or integral LOS "
                   "against a current; Fossen 2021 ch. 12) along a mission's waypoints.")
    default_experiment = PAPER_EXPERIMENT

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.declare_string(
            "mission", DEFAULT_MISSION,
            "the path: a waypoints or lawnmower mission as inline JSON, the name of a shipped one ("
            + ", ".join(EXAMPLES) + ") or a JSON file (fmus/guidance/mission.py)")
        self.position = self.declare("input", POSITION, [0.0] * 3, "m",
                                     ["fed-back north position", "fed-back east position",
                                      "fed-back depth (NED z, down)"])
        self.pose, self.rate, self.acceleration = declare_reference_outputs(self)
        self.errors = self.declare("output", ["cross_track_error", "los_integral"], [None] * 2, "m",
                                   ["cross-track error y_e of the segment flown, to starboard of the path",
                                    "the ILOS integral y_int (0 with plain LOS)"])
        self.gains = self.declare(
            "parameter", ["lookahead", "los_integral_gain", "acceptance"], [LOOKAHEAD, INTEGRAL_GAIN, ACCEPTANCE],
            ["m", "1", "m"],
            ["lookahead distance Delta of the LOS law (fmus/guidance/los.py)",
             "integral gain sigma of integral LOS; 0 = plain LOS",
             "a segment ends when the vehicle is this far from its end along the track"],
            minimum=0.0, exclusive=[True, False, True])

    def setup(self) -> None:
        try:
            data = read_mission(self.mission)
            if data.get("type", "waypoints") not in ("waypoints", "lawnmower"):
                raise MissionError(f"type = {data.get('type')!r}: LOS follows a path, expected "
                                   "'waypoints' or 'lawnmower'")
            _, start, points, limits = waypoints_of(data)
        except MissionError as error:
            raise ModelError(f"parameter mission = {quoted_mission(self.mission)!r}: "
                             f"{error}") from None
        lookahead, sigma, acceptance = (float(v) for v in self.gains.get())
        self.law = LineOfSight(start, points, LosGains(lookahead, sigma, acceptance, limits["speed"],
                                                       limits["acceleration"]))
        self._publish(0.0)

    def step(self, current_time: float, step_size: float) -> None:
        self._publish(step_size)

    def _publish(self, step_size: float) -> None:
        pose, rate, acceleration = self.law.reference(self.position.get(), step_size)
        self.pose.set(pose)
        self.rate.set(rate)
        self.acceleration.set(acceleration)
        self.errors.set(np.array([self.law.cross_track, self.law.integral]))

    def internal_state(self) -> dict:
        law = self.law
        return {"segment": law.segment, "integral": law.integral, "time": law.time, "heading": law.heading}

    def restore_internal_state(self, state: dict) -> None:
        law = self.law
        law.segment, law.integral = int(state["segment"]), float(state["integral"])
        law.time, law.heading = float(state["time"]), float(state["heading"])
