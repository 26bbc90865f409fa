"""The paper's EKF fuses a sensor group only when its sample is new (its counter input
changed); with no counter connected every step is a new sample, as in paper.ssd."""
from __future__ import annotations

import numpy as np

from subjugator.fmus.common.measurement import COUNTER_NAMES, MEASURED_INDEX, MEASURED_STATES, NOISE_STD
from subjugator.fmus.common.vehicle import NOMINAL
from subjugator.fmus.estimator.ekf_fmu import PROCESS_NOISE, SubjugatorEKF, fresh_groups
from subjugator.fmus.estimator.estimator_fmu import INITIAL_STD
from subjugator.fmus.estimator.kalman import ContinuousEKF

SENSOR_COUNTERS = COUNTER_NAMES[:-1]
MEASUREMENT = [0.05, 0.01, -0.01, 0.02, 0.3, 0.01, -0.02, 0.1]
FORCES = [10.0, 10.0, 0.0, 0.0, -20.0, -20.0]


def _slave() -> SubjugatorEKF:
    slave = SubjugatorEKF(instance_name="test")
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    return slave


def _step(slave: SubjugatorEKF, counts: list[int] | None) -> np.ndarray:
    slave.ports.measurements.set(MEASUREMENT)
    slave.ports.forces.set(FORCES)
    if counts is not None:
        slave.ports.counts.set(counts)
    assert slave.do_step(0.0, 0.01)
    return slave.ports.outputs.get()


def _reference() -> ContinuousEKF:
    variance = np.array([NOISE_STD[n] for n in MEASURED_STATES]) ** 2
    return ContinuousEKF(NOMINAL, np.array(PROCESS_NOISE), variance, np.zeros(12),
                         np.diag(np.array(INITIAL_STD) ** 2))


def test_the_ekf_has_the_sensor_groups_counters_but_the_dvls() -> None:
    assert _slave().ports.counts.names == SENSOR_COUNTERS


def test_unconnected_counters_fuse_every_sample_at_every_step_as_before() -> None:
    slave, reference = _slave(), _reference()
    for _ in range(3):
        outputs = _step(slave, None)
        expected = reference.step_from_inputs(MEASUREMENT + FORCES, 0.01)
        assert np.array_equal(outputs, expected)               # bit for bit: the same kernel call


def test_only_new_samples_are_fused() -> None:
    slave, reference = _slave(), _reference()
    counts = [0] * len(SENSOR_COUNTERS)
    assert np.array_equal(_step(slave, counts), reference.step_from_inputs(MEASUREMENT + FORCES, 0.01))
    # nothing new: the prediction alone, so the measured states' variances grow
    before = slave.filter.covariance.diagonal()[MEASURED_INDEX].copy()
    held = _step(slave, counts)
    assert np.all(slave.filter.covariance.diagonal()[MEASURED_INDEX] > before)
    assert np.array_equal(held, reference.step_from_inputs(MEASUREMENT + FORCES, 0.01, np.zeros(0, np.int64)))
    # a new gyro sample: p q r fused (their variances fall), the depth not (its grows)
    counts[SENSOR_COUNTERS.index("count_gyro")] += 1
    before = slave.filter.covariance.diagonal().copy()
    _step(slave, counts)
    after = slave.filter.covariance.diagonal()
    assert np.all(after[3:6] < before[3:6]) and after[8] > before[8]
    rows = fresh_groups((False, True, False, False, False))
    assert rows.tolist() == [1, 2, 3]
    expected = reference.step_from_inputs(MEASUREMENT + FORCES, 0.01, rows)
    assert np.array_equal(slave.ports.outputs.get(), expected)


def test_a_held_sample_fused_again_would_be_counted_twice() -> None:
    """Why fresh samples only: fusing the same depth reading at every step shrinks P_z as
    if each were independent, far below the one sample's variance."""
    fresh, refused = _slave(), _slave()
    counts = [0] * len(SENSOR_COUNTERS)
    for _ in range(10):
        _step(fresh, counts)                 # one sample, then held
        _step(refused, None)                 # re-fused every step
    p_z_fresh = fresh.filter.covariance[8, 8]
    p_z_refused = refused.filter.covariance[8, 8]
    assert p_z_refused < 0.5 * p_z_fresh
    assert p_z_fresh < NOISE_STD["z"] ** 2 * 1.01     # one sample of the depth: about its variance


def test_a_counter_at_minus_one_means_that_group_is_new_at_every_step() -> None:
    assert fresh_groups((True,) * 5) is None
    assert fresh_groups((True, False, False, False, True)).tolist() == [0, 7]
