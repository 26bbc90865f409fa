"""Delayed fixes (fmus/estimator/delayed_fusion.py): a fix fused late at its stamp, by
re-propagation, leaves the filter exactly where fusing it on time would have; an outlier
is gated by its NIS and counted once, however often later fixes re-run its step."""
from __future__ import annotations

import numpy as np

from subjugator.fmus.common.measurement import MEASURED_STATES, NOISE_STD
from subjugator.fmus.common.sensor_models import TRANSCEIVER, usbl_measurement
from subjugator.fmus.common.vehicle import NOMINAL
from subjugator.fmus.estimator.adaptive_kalman import AdaptiveEKF
from subjugator.fmus.estimator.adaptive_presets import PRESETS
from subjugator.fmus.estimator.delayed_fusion import DelayedFusion
from subjugator.fmus.estimator.position_aiding import AidingCounts, AidingModel, Fix

STEP = 0.01
MODEL = AidingModel(np.array(TRANSCEIVER), (0.1, 0.005, np.radians(0.5)), np.zeros((4, 3)), 0.05, 0.003, 1.5)


def _filter() -> AdaptiveEKF:
    ekf = AdaptiveEKF(PRESETS[2], NOMINAL, np.array([NOISE_STD[n] for n in MEASURED_STATES]), 0.01,
                      np.zeros(12), np.full(12, 0.1))
    return ekf


def _run(late: bool, fix_values: np.ndarray, counts: AidingCounts) -> AdaptiveEKF:
    ekf = _filter()
    fusion = DelayedFusion(ekf, 3.0)
    forces = np.array([40.0, 35.0, 5.0, 5.0, 10.0, 10.0])
    measurement = np.zeros(11)
    rows = ekf.rows(np.array([False, True, True, True, True, True, True, True, False, False, False]))
    fix = Fix("usbl", MODEL, fix_values, counts)
    for k in range(200):
        time = (k + 1) * STEP
        fusion.step(time, forces, measurement, rows, STEP)
        if not late and k == 49:
            fusion.fuse(0.5, fix, time - STEP, STEP)         # on time: at its ping, t = 0.5 s
        if late and k == 149:
            fusion.fuse(0.5, fix, time - STEP, STEP)         # a second later, stamped 0.5 s
    return ekf


def test_a_late_fix_fused_at_its_stamp_equals_the_fix_fused_on_time() -> None:
    fix = usbl_measurement(np.array([0.3, 0.1, 0.2]), np.array(TRANSCEIVER))
    on_time, late = _run(False, fix, AidingCounts()), _run(True, fix, AidingCounts())
    assert np.allclose(late.x, on_time.x, rtol=0, atol=1e-12) and np.allclose(late.P, on_time.P, rtol=0, atol=1e-12)
    assert not np.allclose(late.x, _run(True, fix * 0 + usbl_measurement(np.zeros(3), np.array(TRANSCEIVER)),
                                        AidingCounts()).x)     # and the fix did something


def test_an_outlier_is_gated_and_counted_once() -> None:
    counts = AidingCounts()
    outlier = usbl_measurement(np.array([5.0, 5.0, 0.0]), np.array(TRANSCEIVER))   # 7 m off
    ekf = _filter()
    fusion = DelayedFusion(ekf, 3.0)
    rows = ekf.rows(np.zeros(11, dtype=bool))
    for k in range(100):
        fusion.step((k + 1) * STEP, np.zeros(6), np.zeros(11), rows, STEP)
        if k == 10:
            fusion.fuse(0.05, Fix("usbl", MODEL, outlier, counts), k * STEP, STEP)
        if k in (20, 30):         # later fixes re-run the outlier's step
            good = usbl_measurement(np.zeros(3), np.array(TRANSCEIVER))
            fusion.fuse(0.06 + k * 0.001, Fix("usbl", MODEL, good, counts), k * STEP, STEP)
    assert counts.gated["usbl"] == 1 and counts.fused["usbl"] == 2


def test_a_step_split_into_predict_and_correct_is_the_step_to_the_bit() -> None:
    """The FMI 3.0 estimator predicts in a step and corrects in event mode at its DVL
    update clock's tick (fmus/estimator/dvl_update_clock_fmu.py): split so every fifth step,
    the filter, its stored steps and a late fix's replay over them are the joint
    step's to the bit."""
    forces = np.array([40.0, 35.0, 5.0, 5.0, 10.0, 10.0])
    measurement = np.linspace(-0.05, 0.05, 11)
    fix = usbl_measurement(np.array([0.3, 0.1, 0.2]), np.array(TRANSCEIVER))
    runs = []
    for split in (False, True):
        ekf = _filter()
        fusion = DelayedFusion(ekf, 3.0)
        every = ekf.rows(np.array([False, True, True, True, True, True, True, True, False, False, False]))
        with_dvl = ekf.rows(np.ones(11, dtype=bool))
        for k in range(120):
            time, rows = (k + 1) * STEP, with_dvl if k % 5 == 4 else every
            if split and k % 5 == 4:
                fusion.predict(time, forces, measurement, STEP)
                fusion.correct(measurement, rows)
            else:
                fusion.step(time, forces, measurement, rows, STEP)
            if k == 99:
                fusion.fuse(0.5, Fix("usbl", MODEL, fix, AidingCounts()), time - STEP, STEP)
        runs.append(ekf)
    joint, split = runs
    assert np.array_equal(split.x, joint.x) and np.array_equal(split.P, joint.P)
    assert split.nis_dim == joint.nis_dim and np.array_equal(split.outputs, joint.outputs)
