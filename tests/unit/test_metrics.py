"""The run metrics (orchestration/reports/metrics.py) on synthetic signals whose
answers are known: reversal counting, time at saturation, the settling times of
position, velocity and heading, and the paper's combined one."""
from __future__ import annotations

import math

import numpy as np
import pytest

from subjugator.engine.result import RunResult
from subjugator.reports.metrics import (MOTORS, REVERSAL_THRESHOLD_N, combined_settling,
                                           compute_metrics, motor_reversals, ned_velocity,
                                           saturation_time, settling_time, total_variation)

H = 0.01


def grid(duration: float) -> np.ndarray:
    return np.arange(int(round(duration / H)) + 1) * H


def test_a_reversal_is_a_change_over_the_threshold_within_one_step() -> None:
    time = grid(1.0)
    forces = np.zeros((len(time), 6))
    forces[10:, 0] = 107.0                     # 0 -> 107: a step of 107 N, under 150
    forces[20:, 1] = 107.0
    forces[21:, 1] = -107.0                    # +107 -> -107 in one step: 214 N
    forces[30:32, 2] = 80.0
    forces[32:, 2] = -80.0                     # 160 N
    ramp = np.linspace(107.0, -107.0, 21)      # the same swing over 20 steps: no reversal
    forces[50:71, 3] = ramp
    forces[71:, 3] = -107.0
    counted = motor_reversals(time, forces)
    assert counted.tolist() == [0, 1, 1, 0, 0, 0]
    # 100 N: the 107 N steps from 0 count too (motor 3 starts its ramp with one)
    assert motor_reversals(time, forces, threshold=100.0).tolist() == [1, 2, 1, 1, 0, 0]
    assert motor_reversals(time, forces, threshold=200.0).tolist() == [0, 1, 0, 0, 0, 0]
    # only steps ending at or after `after` count
    assert motor_reversals(time, forces, after=0.25).tolist() == [0, 0, 1, 0, 0, 0]
    assert REVERSAL_THRESHOLD_N == 150.0


def test_saturation_time_counts_each_saturated_sample_for_the_step_it_is_held() -> None:
    time = grid(2.0)
    forces = np.zeros((len(time), 6))
    forces[50:150, 0] = 107.0                  # 100 samples held at +107: 1.00 s
    forces[:, 1] = -107.0                      # always at -107: the whole 2 s
    forces[:, 2] = 106.9                       # never quite at the limit
    forces[120:, 3] = np.where(np.arange(len(time) - 120) % 2 == 0, 107.0, 0.0)  # every other
    saturated = saturation_time(time, forces, 107.0)
    np.testing.assert_allclose(saturated[:3], [1.0, 2.0, 0.0], atol=1e-9)
    assert saturated[3] == pytest.approx(0.40, abs=1e-9)       # 40 of the 80 steps from 1.2 s
    np.testing.assert_allclose(saturation_time(time, forces, 107.0, after=1.0)[:2], [0.5, 1.0],
                               atol=1e-9)


def test_total_variation_whole_run_and_after() -> None:
    time = grid(2.0)
    forces = np.zeros((len(time), 6))
    forces[:, 0] = np.where(time < 1.0, 100.0 * time, 100.0)     # 100 N over the first second
    # mean over motors of sum |df| / duration
    assert total_variation(time, forces, 0.0) == pytest.approx(100.0 / 6 / 2.0)
    assert total_variation(time, forces, 1.0) == pytest.approx(0.0)


def test_settling_time_is_the_last_exit_from_the_band() -> None:
    time = grid(20.0)
    error = np.exp(-time)                                      # below 0.5 from ln 2 = 0.693 s on
    assert settling_time(time, error, 0.5) == pytest.approx(0.70)
    error[1000] = 0.6                                          # leaves the band once at 10 s
    assert settling_time(time, error, 0.5) == pytest.approx(10.01)
    assert settling_time(time, np.ones_like(time), 0.5) is None
    assert settling_time(time, np.zeros_like(time), 0.5) == 0.0
    # outside the window (FIRST_LAP_S = 100 s by default) nothing counts
    assert settling_time(time, error, 0.5, window_end=5.0) == pytest.approx(0.70)
    assert combined_settling(7.05, 9.02) == 9.02
    assert combined_settling(7.05, None) is None


def test_ned_velocity_rotates_body_velocity_by_eq_4() -> None:
    body = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    yaw = np.array([math.pi / 2, 0.0, 0.0])
    pitch = np.array([0.0, 0.0, math.pi / 6])
    ned = ned_velocity(np.zeros(3), pitch, yaw, body)
    np.testing.assert_allclose(ned[0], [0.0, 1.0, 0.0], atol=1e-12)     # heading east: surge is east
    np.testing.assert_allclose(ned[1], [0.0, 1.0, 0.0], atol=1e-12)     # sway is starboard = east
    np.testing.assert_allclose(ned[2], [math.cos(math.pi / 6), 0.0, -0.5], atol=1e-12)  # nose up: climbs


def synthetic_run() -> RunResult:
    """A vehicle that reaches a fixed point: position error 2 exp(-t) m (in x), the
    velocity error its rate, the heading error 0.5 exp(-t / 2) rad, and one motor
    that reverses once at 3 s and saturates from 1 s to 2 s."""
    time = grid(30.0)
    n = len(time)
    columns = ["time"]
    data = [time]

    def add(name: str, values) -> None:
        columns.append(name)
        data.append(np.broadcast_to(np.asarray(values, float), (n,)).copy())

    for axis, value in zip("xyz", (5.0, 0.0, 2.0)):
        add(f"guidance.{axis}_d", value)
    for axis in "xyz":
        add(f"guidance.{axis}_d_dot", 0.0)
    add("guidance.yaw_d", 1.0)
    add("plant.x", 5.0 - 2.0 * np.exp(-time))
    add("plant.y", 0.0)
    add("plant.z", 2.0)
    add("plant.u", 2.0 * np.exp(-time))           # heading ~ 1 rad: not along x, so use the yaw
    add("plant.v", 0.0)
    add("plant.w", 0.0)
    add("plant.roll", 0.0)
    add("plant.pitch", 0.0)
    add("plant.yaw", 1.0 + 0.5 * np.exp(-time / 2.0))
    forces = np.zeros((n, 6))
    forces[100:200, 0] = 107.0
    forces[300:, 1] = 100.0
    forces[301:, 1] = -100.0
    for i, motor in enumerate(MOTORS):
        add(f"plant.applied_{motor}", forces[:, i])
    return RunResult(columns, np.column_stack(data), [], 0.0, n - 1)


def test_compute_metrics_on_a_synthetic_run() -> None:
    metrics = compute_metrics(synthetic_run())
    # position error 2 exp(-t) < 0.5 from t = ln 4 = 1.386 s
    assert metrics["settling_time_s"] == pytest.approx(1.39)
    # velocity error |2 exp(-t)| < 0.02 from ln 100 = 4.605 s
    assert metrics["settling_time_velocity_s"] == pytest.approx(4.61)
    # heading 0.5 exp(-t/2) < 2 deg from 2 ln(0.5 / 0.0349) = 5.32 s, < 10 deg from 2.10 s
    assert metrics["settling_time_heading_s"] == pytest.approx(2 * math.log(0.5 / math.radians(2)), abs=0.01)
    assert metrics["settling_time_heading_10deg_s"] == pytest.approx(2 * math.log(0.5 / math.radians(10)),
                                                                      abs=0.01)
    assert metrics["settling_time_combined_s"] == metrics["settling_time_velocity_s"]
    assert metrics["motor_reversals_whole_run"] == 1
    assert metrics["motor_reversals_after_settling"] == 1
    assert metrics["motor_reversals_per_motor_whole_run"]["f_xR"] == 1
    assert metrics["saturation_time_s"]["f_xL"] == pytest.approx(1.0)
    assert metrics["saturation_time_after_settling_s"]["f_xL"] == pytest.approx(2.0 - 1.39)
    assert metrics["saturation_time_max_s"] == pytest.approx(1.0)
    assert metrics["reversal_threshold_N"] == 150.0
    assert metrics["max_position_error_after_settling_m"] < 0.5
    assert compute_metrics(synthetic_run(), reversal_threshold=250.0)["motor_reversals_whole_run"] == 0
