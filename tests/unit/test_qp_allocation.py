"""The weighted least-squares QP allocation (fmus/controller/qp_allocation.py): exact where
the demand fits, priority order kept where it does not, box limits at the effectiveness."""
from __future__ import annotations

import numpy as np
import pytest

from subjugator.fmus.common.vehicle import NOMINAL, allocation_matrix
from subjugator.fmus.controller.allocation import QP, Allocator
from subjugator.fmus.controller.pd_law import KD, KP, PDController, PDGains
from subjugator.fmus.controller.qp_allocation import FAULT_PRIORITY_WEIGHTS, PRIORITY_WEIGHTS, QpAllocator
from subjugator.fmus.controller.sliding_mode import (ETA, LAMBDA, PHI, UNCERTAINTY_BOUND,
                                                     SlidingModeController, SlidingModeGains)

B = allocation_matrix(NOMINAL)
T = NOMINAL.thrust_max
X, Y, Z, K, M, N = range(6)


def test_a_feasible_demand_is_met() -> None:
    qp = QpAllocator(B, T)
    rng = np.random.default_rng(1)
    for _ in range(50):
        forces = rng.uniform(-0.95 * T, 0.95 * T, 6)
        tau = B @ forces
        np.testing.assert_allclose(B @ qp.commands(tau), tau, atol=1e-3)   # N, N.m


def test_no_motor_exceeds_its_box() -> None:
    qp = QpAllocator(B, T)
    qp.set_effectiveness([1.0, 0.5, 1.0, 1.0, 0.0, 1.0])
    rng = np.random.default_rng(2)
    for _ in range(50):
        delivered = qp.delivered(rng.normal(0.0, 400.0, 6))
        assert np.all(np.abs(delivered) <= T * qp.effectiveness + 1e-12)


def test_the_weights_put_depth_and_heading_before_surge_and_sway() -> None:
    w = PRIORITY_WEIGHTS
    assert min(w[Z], w[N]) > max(w[K], w[M]) > max(w[X], w[Y])


def test_a_saturated_surge_pair_keeps_the_heading_and_gives_up_surge() -> None:
    """X = 300 N and N = 30 N.m is beyond the surge pair (214 N, 79 N.m together):
    the heading moment is met, and surge gets what is left."""
    qp = QpAllocator(B, T)
    forces = qp.commands(np.array([300.0, 0.0, 0.0, 0.0, 0.0, 30.0]))
    achieved = B @ forces
    assert achieved[N] == pytest.approx(30.0, abs=0.1)
    half_width = NOMINAL.width / 2.0
    left = 2.0 * T - 30.0 / half_width              # what surge can have beside N = 30 N.m
    assert achieved[X] == pytest.approx(left, abs=0.5)
    assert max(abs(forces[0]), abs(forces[1])) == pytest.approx(T)


def test_a_saturated_heave_pair_keeps_depth_before_pitch() -> None:
    """Z = -200 N with M = 40 N.m is beyond the heave pair: depth gives up less than a
    hundredth of what pitch gives up, each as a share of its demand."""
    qp = QpAllocator(B, T)
    achieved = B @ qp.commands(np.array([0.0, 0.0, -200.0, 0.0, 40.0, 0.0]))
    depth_loss = 1.0 - achieved[Z] / -200.0
    pitch_loss = 1.0 - achieved[M] / 40.0
    assert 0.0 <= depth_loss < 0.01 * pitch_loss
    assert pitch_loss > 0.5


def test_a_dead_heave_motor_leaves_all_depth_to_the_other() -> None:
    """The vehicle is then underactuated in Z and M: depth has priority, pitch yields."""
    qp = QpAllocator(B, T)
    qp.set_effectiveness([1.0, 1.0, 1.0, 1.0, 0.0, 1.0])
    forces = qp.commands(np.array([0.0, 0.0, -80.0, 0.0, 0.0, 0.0]))
    assert forces[4] == 0.0
    assert (B @ forces)[Z] == pytest.approx(-80.0, abs=0.1)


def test_a_weak_motor_is_commanded_more_to_deliver_the_same() -> None:
    qp = QpAllocator(B, T)
    qp.set_effectiveness([0.5, 1.0, 1.0, 1.0, 1.0, 1.0])
    tau = np.array([40.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    forces = qp.commands(tau)
    np.testing.assert_allclose(B @ (forces * qp.effectiveness), tau, atol=1e-3)
    assert forces[0] == pytest.approx(2.0 * forces[1], rel=1e-4)


def test_the_laws_take_the_qp_as_their_allocation() -> None:
    """The SMC and the PD in mode qp: within the motors' reach, the same wrench as the
    kernel's exact allocation; beyond it, every motor within its limit."""
    gains = SlidingModeGains(np.array(LAMBDA), np.array(ETA), np.array(PHI), UNCERTAINTY_BOUND)
    state = np.zeros(12)
    near = np.array([0.05, 0.0, 0.02, 0.0, 0.0, 0.01])
    far = np.array([6.0, 0.0, 4.0, 0.0, 0.0, 1.5])
    smc_qp = SlidingModeController(NOMINAL, gains, QP)
    smc_scale = SlidingModeController(NOMINAL, gains, 1)
    f_qp, s_qp = smc_qp.compute(state, near, np.zeros(6), np.zeros(6))
    f_scale, s_scale = smc_scale.compute(state, near, np.zeros(6), np.zeros(6))
    np.testing.assert_array_equal(s_qp, s_scale)
    np.testing.assert_allclose(B @ f_qp, B @ f_scale, atol=1e-2)
    outputs = smc_qp.outputs([*far, *[0.0] * 12, *state])
    assert np.all(np.abs(outputs[:6]) <= T)
    pd = PDController(PDGains(np.array(KP), np.array(KD)), allocation=QP)
    forces, _ = pd.compute(state, far, np.zeros(6), np.zeros(6))
    assert np.all(np.abs(forces) <= T)


def test_the_forces_depend_on_the_demand_alone_not_on_the_calls_before() -> None:
    """An exact minimiser: the same demand gives the same forces to the bit whatever the
    allocator solved before (so every FMI host of the controller computes the same forces),
    and they satisfy the QP's optimality conditions (a free force's gradient is 0, a force
    at a bound is pushed outward)."""
    rng = np.random.default_rng(11)
    demands = rng.normal(0.0, 120.0, (300, 6))
    fresh = QpAllocator(B, T)
    used = QpAllocator(B, T)
    for tau in rng.normal(0.0, 200.0, (50, 6)):
        used.delivered(tau)
    for tau in demands:
        a, b = fresh.delivered(tau), used.delivered(tau)
        assert np.array_equal(a, b)
        x = a / T
        gradient = fresh._hessian @ x + fresh._demand_to_linear @ tau
        free = np.abs(x) < 1.0 - 1e-9
        assert np.all(np.abs(gradient[free]) < 1e-7)
        assert np.all(gradient[~free] * np.sign(x[~free]) <= 1e-7)


def test_a_declared_fault_switches_to_the_fault_priorities_and_back() -> None:
    """With every motor healthy the allocation is the healthy QP's; once one motor's
    effectiveness is below 1 it is the fault weights' (heading yields before surge), with
    that motor in its box; healthy again, the healthy QP's, as at the start."""
    allocator = Allocator(np.linalg.inv(B), T, QP)
    healthy = QpAllocator(B, T, PRIORITY_WEIGHTS)
    faulty = QpAllocator(B, T, FAULT_PRIORITY_WEIGHTS)
    faulty.set_effectiveness([1.0, 1.0, 1.0, 1.0, 0.0, 1.0])
    too_much = np.array([300.0, 0.0, 0.0, 0.0, 0.0, 60.0])     # more surge and yaw than the pair has
    np.testing.assert_array_equal(allocator(too_much), healthy.commands(too_much))
    allocator.set_effectiveness([1.0, 1.0, 1.0, 1.0, 0.0, 1.0])
    forces = allocator(too_much)
    np.testing.assert_array_equal(forces, faulty.commands(too_much))
    assert forces[4] == 0.0
    surge = lambda f: (B @ f)[X]                                    # noqa: E731
    yaw = lambda f: (B @ f)[N]                                      # noqa: E731
    assert surge(forces) > surge(healthy.commands(too_much)) + 10.0    # surge before heading now
    assert yaw(forces) < yaw(healthy.commands(too_much))
    allocator.set_effectiveness(np.ones(6))
    np.testing.assert_array_equal(allocator(too_much), healthy.commands(too_much))
