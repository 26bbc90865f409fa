"""Integral LOS in a 0.2 m/s cross current (fmus/guidance/los_fmu.py): the SMC fed back
the true state follows a 60 m line north while the current sets east.

Plain LOS rests where the course's pull towards the path cancels the drift the velocity
loop leaves (Delta tan(asin(v / U)): 6.6 cm here, the SMC's sway loop already cancels
most of the 0.2 m/s); integral LOS turns the course into the drift and rests on the path."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from subjugator import api
from subjugator.fmus.common.vehicle import MOTOR_NAMES, STATE_NAMES
from subjugator.paths import SYSTEMS_DIRECTORY
from subjugator.systems.builder import build_system
from subjugator.systems.definition import Link, Part, SystemDefinition
from subjugator.systems.definitions import CONTROLLER, PAPER_PLANT, REFERENCE

LINE = {"type": "waypoints", "start": {"x": 0.0, "y": 0.0, "z": 2.0},
        "waypoints": [{"x": 60.0, "y": 0.0, "z": 2.0}]}
STOP = 150.0
#: After convergence: from 60 s (the integral's transient is over by 40 s) to the line's end.
CONVERGED = (60.0, 140.0)


def cross_track(integral_gain: float, current_east: float) -> np.ndarray:
    """The cross-track error over CONVERGED, m."""
    definition = SystemDefinition(
        "ilos_truth.ssd", "subjugator_ilos_truth",
        (Part("guidance", "SubjugatorLOS", {"mission": json.dumps(LINE), "los_integral_gain": integral_gain}),
         CONTROLLER, PAPER_PLANT),
        (Link("guidance", "controller", REFERENCE), Link("plant", "controller", STATE_NAMES),
         Link("controller", "plant", MOTOR_NAMES), Link("plant", "guidance", ("x", "y", "z"))), stop_time=STOP)
    structure = dataclasses.replace(build_system(definition), base_directory=SYSTEMS_DIRECTORY)
    run = api.simulate(structure, parameters={"plant.current_east": current_east, "plant.initial_z": 2.0})
    assert run.ok, run.result.error
    t = np.asarray(run["time"])
    window = (t >= CONVERGED[0]) & (t <= CONVERGED[1])
    return np.asarray(run["guidance.cross_track_error"])[window]


def test_integral_los_holds_the_line_within_0_2_m_in_a_0_2_m_s_cross_current() -> None:
    error = cross_track(0.5, 0.2)
    assert np.max(np.abs(error)) <= 0.2
    assert np.max(np.abs(error)) <= 0.01        # in fact it rests on the line


def test_plain_los_rests_off_the_line() -> None:
    error = cross_track(0.0, 0.2)
    assert np.mean(error) == pytest.approx(0.066, abs=0.01)
