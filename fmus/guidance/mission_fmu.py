"""Guidance FMU: a mission (waypoints, station keeping, depth and heading steps, a
lawnmower survey; mission.py) as the guidance role's reference.

A drop-in for SubjugatorGuidance (the paper's circle, circle_fmu.py): the same
18 outputs, the desired pose, its rate and its acceleration (docs/interfaces.md),
at the start time and at the end of every communication step.  The mission is
the String parameter ``mission``:

* inline JSON, a text that starts with ``{`` (what the project's systems bind,
  so that a system file says everything it flies);
* the name of a mission shipped in the FMU (mission.EXAMPLES: ``square``,
  ``station_keeping``, ``depth_steps``, ``heading_steps``, ``lawnmower``);
* or the path of a JSON file, absolute or relative to the working directory of
  the process that runs the FMU.

A mission that cannot be flown is refused at initialisation, by name:
"guidance: parameter mission = '...': waypoints[2].z = -1.0: a depth must be >= 0 m".
Mission time starts at the experiment's start time.
"""
from __future__ import annotations

from ..common.fmi_slave import ModelError, SubjugatorSlave
from ..common.reference import declare_reference_outputs
from ..common.scenario import PAPER_EXPERIMENT
from .mission import EXAMPLES, MissionError, load_mission, quoted_mission

#: The mission a fresh FMU flies.
DEFAULT_MISSION = "station_keeping"
class SubjugatorMission(SubjugatorSlave):
    """Reference from a mission: the desired pose, its rate and its acceleration."""

    component = "guidance"
    description = ("Mission guidance for Subjugator: waypoints, station keeping, depth and heading "
                   "steps, lawnmower survey, as minimum-jerk segments (continuous rate and acceleration).")
    default_experiment = PAPER_EXPERIMENT

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.declare_string(
            "mission", DEFAULT_MISSION,
            "the mission: inline JSON, the name of a shipped one (" + ", ".join(EXAMPLES)
            + ") or a JSON file (fmus/guidance/mission.py)")
        self.pose, self.rate, self.acceleration = declare_reference_outputs(self)
        self.start_time = 0.0

    def setup_experiment(self, start_time: float, stop_time, tolerance) -> None:
        self.start_time = start_time

    def setup(self) -> None:
        try:
            self.plan = load_mission(self.mission)
        except MissionError as error:
            raise ModelError(f"parameter mission = {quoted_mission(self.mission)!r}: {error}") from None
        self._publish(self.start_time)

    def step(self, current_time: float, step_size: float) -> None:
        self._publish(current_time + step_size)

    def _publish(self, time: float) -> None:
        pose, rate, acceleration = self.plan.reference(time - self.start_time)
        self.pose.set(pose)
        self.rate.set(rate)
        self.acceleration.set(acceleration)
