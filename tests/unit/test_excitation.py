"""Excitation missions (fmus/guidance/excitation.py): the signals, the reference's
consistency, and the refusals."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest

from subjugator.fmus.guidance.excitation import prbs_bits
from subjugator.fmus.guidance.mission import MissionError, build_mission, load_mission


@pytest.mark.parametrize("order", [5, 7, 9])
def test_prbs_is_a_maximum_length_sequence(order):
    period = 2 ** order - 1
    bits = prbs_bits(order, 3, 2 * period)
    windows = {tuple(bits[i:i + order]) for i in range(period)}
    assert len(windows) == period                 # every non-zero state once
    assert bits[:period].sum() == 1.0             # one more +1 than -1
    assert np.array_equal(bits[:period], bits[period:])


def _mission(channels, duration=40.0, **extra):
    return {"type": "excitation", "start": {"z": 5.0}, "duration": duration, "channels": channels, **extra}


@pytest.mark.parametrize("channels", [
    [{"dof": "u", "signal": "prbs", "amplitude": 0.1, "offset": 0.2, "bit_time": 2.0}],
    [{"dof": "v", "signal": "chirp", "amplitude": 0.1, "f0": 0.05, "f1": 0.4},
     {"dof": "r", "signal": "prbs", "amplitude": 8.0, "offset": 3.0}],
    [{"dof": "u", "signal": "chirp", "amplitude": 0.1, "offset": 0.2},
     {"dof": "r", "signal": "zigzag", "amplitude": 20.0, "switch_time": 5.0, "hold": 4.0},
     {"dof": "w", "signal": "zigzag", "amplitude": 0.5, "switch_time": 6.0, "hold": 4.0}],
])
def test_rate_and_acceleration_are_the_derivatives_of_the_reference(channels):
    plan = build_mission(_mission(channels))
    h = 1e-3
    for t in np.linspace(1.0, 38.0, 23):
        pose_minus, rate_minus, _ = plan.reference(t - h)
        pose_plus, rate_plus, _ = plan.reference(t + h)
        _, rate, acceleration = plan.reference(t)
        difference = pose_plus - pose_minus
        difference[5] = (difference[5] + np.pi) % (2 * np.pi) - np.pi
        assert np.allclose(difference / (2 * h), rate, atol=2e-3)
        assert np.allclose((rate_plus - rate_minus) / (2 * h), acceleration, atol=2e-2)


def test_static_offset_moves_the_operating_point():
    plan = build_mission(_mission([{"dof": "u", "signal": "prbs", "amplitude": 0.1, "offset": 0.2}], 60.0))
    speeds = np.array([np.hypot(*plan.reference(t)[1][:2]) for t in np.arange(6.0, 54.0, 0.5)])
    assert np.all(speeds > 0.09) and np.all(speeds < 0.31)
    assert 0.15 < speeds.mean() < 0.25


def test_zigzag_alternates_the_heading():
    plan = build_mission(_mission([{"dof": "r", "signal": "zigzag", "amplitude": 20.0, "switch_time": 5.0,
                                    "hold": 5.0}]))
    headings = [np.degrees(plan.reference(t)[0][5]) for t in (9.0, 19.0, 29.0)]
    assert headings == pytest.approx([20.0, -20.0, 20.0], abs=0.05)


def test_reference_starts_and_ends_at_rest():
    plan = load_mission(json.dumps(_mission([{"dof": "u", "signal": "prbs", "amplitude": 0.1, "offset": 0.2},
                                             {"dof": "r", "signal": "chirp", "amplitude": 10.0}])))
    for t in (0.0, plan.end_time + 1.0):
        _, rate, acceleration = plan.reference(t)
        assert not rate.any() and not acceleration.any()


@pytest.mark.parametrize("channel, words", [
    ({"dof": "p", "signal": "prbs", "amplitude": 2.0, "offset": 1.0}, "wind the roll or pitch up"),
    ({"dof": "u", "signal": "zigzag", "amplitude": 2.0}, "yaw (r) or depth (w)"),
    ({"dof": "u", "signal": "prbs", "amplitude": 0.6, "offset": 0.6}, "more than envelope"),
    ({"dof": "w", "signal": "chirp", "amplitude": 0.1, "offset": -0.3}, "above the surface"),
    ({"dof": "x", "signal": "prbs", "amplitude": 0.1}, r"channels\[0\]\.dof"),
])
def test_refusals_name_the_key(channel, words):
    with pytest.raises(MissionError, match=words if words.startswith("channels") else re.escape(words)):
        build_mission(_mission([channel]))
