"""SubjugatorAdaptiveEKF's FMU class in this interpreter: it fuses a sensor group only
when its counter changes (the DVL only when valid too), starts at the initial state plus
the offset, refuses an unknown preset by name, and publishes what its filter holds."""
from __future__ import annotations

import numpy as np
import pytest

from subjugator.fmus.common.fmi_slave import ModelError
from subjugator.fmus.common.measurement import COUNTER_NAMES
from subjugator.fmus.common.sensor_models import GYRO_BIAS
from subjugator.fmus.estimator.adaptive_ekf_fmu import SubjugatorAdaptiveEKF
from subjugator.fmus.estimator.adaptive_kalman import AUGMENTED_UNITS


def _slave(preset: int = 1, **reals) -> SubjugatorAdaptiveEKF:
    slave = SubjugatorAdaptiveEKF(instance_name="test")
    slave.preset = preset
    for name, value in reals.items():
        slave.set_real([next(v.value_reference for v in slave.vars.values() if v.name == name)], [value])
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    return slave


def _step(slave, counts, valid=1) -> int:
    slave.ports.counts.set(counts)
    slave.ports.dvl_valid.set([valid])
    assert slave.do_step(0.0, 0.01)
    return slave.nis_dim_output.get()[0]


def test_only_new_samples_are_fused() -> None:
    slave = _slave(preset=1)
    counts = [0] * len(COUNTER_NAMES)
    assert _step(slave, counts) == 11                      # from the start values -1: all new
    assert _step(slave, counts) == 0                       # nothing new: prediction only
    assert slave.nis_output.get()[0] == 0.0
    counts[COUNTER_NAMES.index("count_gyro")] += 1
    assert _step(slave, counts) == 3                       # p q r
    counts[COUNTER_NAMES.index("count_depth")] += 1
    counts[COUNTER_NAMES.index("count_compass")] += 1
    assert _step(slave, counts) == 2
    counts[COUNTER_NAMES.index("count_dvl")] += 1
    assert _step(slave, counts, valid=0) == 0              # a ping without bottom lock
    counts[COUNTER_NAMES.index("count_dvl")] += 1
    assert _step(slave, counts, valid=1) == 3
    assert _step(slave, counts, valid=1) == 0              # the same ping is not fused twice


def test_unconnected_counters_mean_a_sample_every_step() -> None:
    slave = _slave(preset=0)
    assert _step(slave, [-1] * len(COUNTER_NAMES), valid=0) == 8          # the paper's eight, no DVL
    assert _step(slave, [-1] * len(COUNTER_NAMES), valid=0) == 8


def test_the_initial_estimate_is_the_initial_state_plus_the_offset() -> None:
    slave = _slave(preset=2, initial_z=1.0, initial_offset_z=0.05, initial_offset_yaw=0.02)
    estimate = dict(zip(slave.ports.estimate.names, slave.ports.estimate.get()))
    assert estimate["z"] == pytest.approx(1.05) and estimate["yaw"] == pytest.approx(0.02)
    augmented = slave.augmented_output.as_dict()
    sigma = slave.augmented_sigma_output.as_dict()
    assert set(augmented) == set(AUGMENTED_UNITS)
    assert sigma["sigma_log_scale"] == 0.0 and sigma["sigma_log_drag_u"] == pytest.approx(0.5)   # realistic: per axis
    assert sigma["sigma_gyro_bias_p"] == pytest.approx(GYRO_BIAS[0])          # the gyro FMU's prior


def test_an_unknown_preset_is_refused_by_name() -> None:
    slave = SubjugatorAdaptiveEKF(instance_name="test")
    slave.preset = 3
    slave.enter_initialization_mode()
    with pytest.raises(ModelError, match=r"parameter preset = 3 must be one of 0 \(no_dvl\), 1 \(dvl\), 2 \(realistic\)"):
        slave.exit_initialization_mode()


def test_the_correlations_and_variances_are_the_filters_covariance() -> None:
    slave = _slave(preset=0)
    for _ in range(20):
        _step(slave, [-1] * len(COUNTER_NAMES), valid=0)
    p = slave.filter.P[:12, :12]
    sigma = np.sqrt(np.diag(p))
    np.testing.assert_allclose(slave.ports.variance.get(), np.diag(p))
    rho = slave.correlation_output.as_dict()
    assert rho["rho_u_x"] == pytest.approx(p[0, 6] / (sigma[0] * sigma[6]))
    assert abs(rho["rho_u_x"]) > 0.01                     # dead reckoning correlates them
