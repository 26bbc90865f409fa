"""Line-of-sight guidance (fmus/guidance/los.py): geometry, the course law, the integral,
and a kinematic vehicle in a cross drift."""
from __future__ import annotations

import math

import numpy as np
import pytest

from subjugator.fmus.guidance.los import LineOfSight, LosGains
from subjugator.fmus.guidance.mission_trajectory import Waypoint

START = np.array([0.0, 0.0, 2.0, 0.0])
#: From the start, 50 m north at 2 m depth.
NORTH = [Waypoint(50.0, 0.0, 2.0, None, 0.4, 0.0)]


def test_the_course_points_back_to_the_path_from_starboard() -> None:
    law = LineOfSight(START, NORTH, LosGains(lookahead=2.0, acceleration=0.0))
    pose, rate, _ = law.reference(np.array([5.0, 1.0, 2.0]), 0.01)
    assert law.cross_track == pytest.approx(1.0)
    assert pose[5] == pytest.approx(-math.atan(1.0 / 2.0))       # chi_d = pi_p - atan(y_e / Delta)
    assert rate[:2] == pytest.approx([0.4 * math.cos(pose[5]), 0.4 * math.sin(pose[5])])
    assert pose[:2] == pytest.approx([5.0, 1.0])                  # no horizontal pose error


def test_the_dive_to_the_first_waypoint_is_a_pose_to_reach() -> None:
    survey = [Waypoint(0.0, 0.0, 2.0, None, 0.4, 0.0), *NORTH]
    law = LineOfSight(np.array([0.0, 0.0, 0.0, 0.0]), survey, LosGains())
    pose, rate, _ = law.reference(np.zeros(3), 0.01)
    assert pose[:3] == pytest.approx([0.0, 0.0, 2.0]) and not rate.any()
    law.reference(np.array([0.0, 0.0, 1.8]), 0.01)
    assert law.segment == 1


def _drift(gains: LosGains, drift: float, seconds: float) -> tuple[float, LineOfSight]:
    """A vehicle that flies the commanded velocity exactly, plus a constant drift east."""
    law = LineOfSight(START, NORTH, gains)
    position, h = np.array([0.0, 0.0, 2.0]), 0.01
    for _ in range(int(seconds / h)):
        _, rate, _ = law.reference(position, h)
        position = position + h * (rate[:3] + np.array([0.0, drift, 0.0]))
    return law.cross_track, law


def test_plain_los_rests_off_the_path_in_a_drift() -> None:
    """y_e = Delta tan(asin(v_c / U)) (the module docstring)."""
    cross, _ = _drift(LosGains(lookahead=2.0, acceleration=0.0), 0.1, 80.0)
    assert cross == pytest.approx(2.0 * math.tan(math.asin(0.1 / 0.4)), rel=1e-3)


def test_integral_los_rests_on_the_path_with_a_crab_angle() -> None:
    cross, law = _drift(LosGains(lookahead=2.0, integral_gain=0.5, acceleration=0.0), 0.1, 100.0)
    assert abs(cross) < 1e-3
    crab = math.atan(0.5 * law.integral / 2.0)
    assert math.sin(crab) * 0.4 == pytest.approx(0.1, rel=1e-2)   # the course turned into the drift
