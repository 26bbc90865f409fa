"""The sliding-mode law's integral action and eta from the bounds (fmus/controller/integral_action.py)."""
from __future__ import annotations

import numpy as np
import pytest

from subjugator.fmus.common.vehicle import NOMINAL, VehicleDynamics
from subjugator.fmus.controller.integral_action import (DISTURBANCE_BOUND, REACHING_SURFACE, REACHING_TIME,
                                                        DisturbanceEstimate, eta_from_bounds)
from subjugator.fmus.controller.sliding_mode import (ETA, LAMBDA, PHI, UNCERTAINTY_BOUND,
                                                     SlidingModeController, SlidingModeGains)
from subjugator.fmus.controller.smc_fmu import SubjugatorSMC

MASS = VehicleDynamics(NOMINAL).mass_diagonal


def test_eta_from_the_bounds_is_the_disturbance_and_the_reaching_margin() -> None:
    eta = eta_from_bounds(MASS, DISTURBANCE_BOUND, REACHING_SURFACE, REACHING_TIME)
    np.testing.assert_allclose(eta, np.array(DISTURBANCE_BOUND) + MASS * np.array(REACHING_SURFACE) / REACHING_TIME)
    # heave: 20 N + 114.9 kg x 1 m/s / 1 s
    assert eta[2] == pytest.approx(20.0 + 114.87695743, rel=1e-6)


def test_a_reaching_time_of_zero_is_refused() -> None:
    with pytest.raises(ValueError, match="reaching_time"):
        eta_from_bounds(MASS, DISTURBANCE_BOUND, REACHING_SURFACE, 0.0)


def test_the_estimate_follows_s_and_stops_at_its_bound() -> None:
    estimate = DisturbanceEstimate(np.full(6, 0.5), np.array(ETA), np.array(PHI), np.array(DISTURBANCE_BOUND))
    s = np.array([0.0, 0.0, -0.01, 0.0, 0.0, 0.0])
    estimate.advance(s, 0.01)
    # k_I = eta / phi x omega_I = 180 / 0.2 x 0.5 = 450 N/m; one step: 450 x -0.01 x 0.01
    assert estimate.estimate[2] == pytest.approx(-0.045)
    for _ in range(100000):
        estimate.advance(s, 0.01)
    assert estimate.estimate[2] == -DISTURBANCE_BOUND[2]


def test_the_estimate_is_subtracted_from_the_demand() -> None:
    """With d^ = -10 N in heave, the law adds 10 N downward to the same kernel demand."""
    gains = SlidingModeGains(np.array(LAMBDA), np.array(ETA), np.array(PHI), UNCERTAINTY_BOUND,
                             integral_rate=(0.0, 0.0, 0.5, 0.0, 0.0, 0.0))
    plain = SlidingModeController(NOMINAL, SlidingModeGains(np.array(LAMBDA), np.array(ETA), np.array(PHI),
                                                            UNCERTAINTY_BOUND), 1)
    law = SlidingModeController(NOMINAL, gains, 1)
    law.disturbance.estimate = np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])
    state, pose_d = np.zeros(12), np.array([0.0, 0.0, 0.001, 0.0, 0.0, 0.0])
    f_plain, _ = plain.compute(state, pose_d, np.zeros(6), np.zeros(6))
    f_law, _ = law.compute(state, pose_d, np.zeros(6), np.zeros(6))
    B = np.linalg.inv(law.model.allocation_inverse)
    np.testing.assert_allclose(B @ f_law - B @ f_plain, [0, 0, 10.0, 0, 0, 0], atol=1e-9)


def _slave(**reals: float) -> SubjugatorSMC:
    slave = SubjugatorSMC(instance_name="integral-test")
    refs = {v.name: v.value_reference for v in slave.vars.values()}
    for name, value in reals.items():
        if name == "eta_source":
            slave.set_integer([refs[name]], [int(value)])
        else:
            slave.set_real([refs[name]], [value])
    return slave


def test_the_fmu_derives_eta_from_its_bound_parameters() -> None:
    slave = _slave(eta_source=1, disturbance_bound_w=12.0, reaching_surface_w=0.5, reaching_time=2.0)
    slave.exit_initialization_mode()
    assert slave.law.gains.eta[2] == pytest.approx(12.0 + MASS[2] * 0.5 / 2.0)


def test_an_unknown_eta_source_is_refused_by_name() -> None:
    slave = _slave(eta_source=2)
    with pytest.raises(Exception):
        slave.exit_initialization_mode()
    assert any("parameter eta_source = 2" in m.msg for m in slave.log_queue)


def test_the_fmu_state_keeps_the_estimate() -> None:
    slave = _slave(integral_rate_w=0.5)
    slave.exit_initialization_mode()
    slave.law.disturbance.estimate = np.array([0.0, 0.0, -7.0, 0.0, 0.0, 0.0])
    saved = slave._get_fmu_state()
    slave.law.disturbance.estimate = np.zeros(6)
    slave._set_fmu_state(saved)
    assert slave.law.disturbance.estimate[2] == -7.0
