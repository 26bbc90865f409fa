"""Control allocation under saturation (fmus/controller/allocation.py), property-style:
for any demanded wrench tau, no motor exceeds its limit, a feasible demand is met
exactly, and the direction-keeping modes deliver a wrench parallel to the demand
(``scale``: the whole 6-D wrench; ``moments_first``: the force and the moment each),
as large as the motors allow."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from subjugator.fmus.common.vehicle import NOMINAL, THRUST_MAX, allocation_matrix
from subjugator.fmus.controller.allocation import (CLIP, KERNEL_MODES, MOMENTS_FIRST, PAIRS, QP, SCALE, allocate,
                                                   check_mode)
from subjugator.fmus.controller.pd_law import KD, KP, PDController, PDGains

B = allocation_matrix(NOMINAL)
B_INVERSE = np.linalg.inv(B)
PROPERTY = settings(max_examples=400, deadline=None)
component = st.floats(-2000.0, 2000.0, allow_nan=False, allow_infinity=False)
wrench = st.lists(component, min_size=6, max_size=6).map(np.array)
limit = st.floats(1.0, 500.0)


def parallel(achieved: np.ndarray, demanded: np.ndarray) -> float:
    """cos of the angle between two vectors (1: same direction); 1 if both are zero."""
    a, d = np.linalg.norm(achieved), np.linalg.norm(demanded)
    if d < 1e-9:
        return 1.0 if a < 1e-9 else 0.0
    return float(achieved @ demanded / (a * d)) if a > 0 else 0.0


@PROPERTY
@given(wrench, limit, st.sampled_from(sorted(KERNEL_MODES)))
def test_no_motor_exceeds_the_limit(tau, thrust_max, mode) -> None:
    forces = allocate(tau, B_INVERSE, thrust_max, mode)
    assert np.all(np.abs(forces) <= thrust_max)


@PROPERTY
@given(wrench, st.sampled_from(sorted(KERNEL_MODES)))
def test_a_feasible_demand_is_met_exactly(tau, mode) -> None:
    ideal = B_INVERSE @ tau
    largest = np.max(np.abs(ideal))
    feasible = tau * (0.999 * THRUST_MAX / largest) if largest > 0.999 * THRUST_MAX else tau
    np.testing.assert_allclose(B @ allocate(feasible, B_INVERSE, THRUST_MAX, mode), feasible,
                               rtol=1e-12, atol=1e-9)


@PROPERTY
@given(wrench, limit)
def test_scale_keeps_the_direction_of_the_whole_wrench(tau, thrust_max) -> None:
    """B f = a tau with a in (0, 1], and a as large as it can be: a motor at its limit
    whenever the demand is not feasible."""
    forces = allocate(tau, B_INVERSE, thrust_max, SCALE)
    achieved = B @ forces
    if np.linalg.norm(tau) < 1e-9:
        return
    a = float(achieved @ tau / (tau @ tau))
    assert 0.0 < a <= 1.0 + 1e-12
    np.testing.assert_allclose(achieved, a * tau, rtol=1e-9, atol=1e-9 * np.linalg.norm(tau))
    if np.max(np.abs(B_INVERSE @ tau)) > thrust_max:
        assert np.max(np.abs(forces)) == pytest.approx(thrust_max, rel=1e-12)


@PROPERTY
@given(wrench, limit)
def test_moments_first_keeps_the_moment_and_the_direction_of_the_force(tau, thrust_max) -> None:
    """B f = [a F; T] with a in [0, 1] as large as fits, or [0; b T] when the moment
    alone does not fit."""
    forces = allocate(tau, B_INVERSE, thrust_max, MOMENTS_FIRST)
    achieved = B @ forces
    moment_alone = B_INVERSE[:, 3:] @ tau[3:]
    tolerance = 1e-9 * (1.0 + np.linalg.norm(tau))
    if np.max(np.abs(moment_alone)) > thrust_max:
        np.testing.assert_allclose(achieved[:3], 0.0, atol=tolerance)
        assert parallel(achieved[3:], tau[3:]) == pytest.approx(1.0, abs=1e-12)
        assert np.max(np.abs(forces)) == pytest.approx(thrust_max, rel=1e-12)
        return
    np.testing.assert_allclose(achieved[3:], tau[3:], atol=tolerance)
    if np.linalg.norm(tau[:3]) > 1e-9:
        assert parallel(achieved[:3], tau[:3]) == pytest.approx(1.0, abs=1e-12)
        a = float(achieved[:3] @ tau[:3] / (tau[:3] @ tau[:3]))
        # round-off in a grows as the force is small beside the whole demand
        slack = 1e-12 * max(1.0, float(np.linalg.norm(tau) / np.linalg.norm(tau[:3])))
        assert -slack <= a <= 1.0 + slack
        if np.max(np.abs(B_INVERSE @ tau)) > thrust_max:    # cut: some motor is at its limit
            assert a < 1.0
            assert np.max(np.abs(forces)) == pytest.approx(thrust_max, rel=1e-9)


#: Subjugator's motor pairs (eq 14): the motors and the components of tau each one serves.
PAIR_MOTORS = ((0, 1), (2, 3), (4, 5))
PAIR_DOFS = ((0, 5), (1, 3), (2, 4))


@PROPERTY
@given(wrench, limit)
def test_pairs_scales_each_pair_on_its_own(tau, thrust_max) -> None:
    """Each pair's part of B f is its demanded (force, moment) times its own a in (0, 1],
    as large as it can be: 1 when the pair's demand fits, a motor of the pair at its
    limit when it does not; the other pairs are not cut by a saturated one."""
    forces = allocate(tau, B_INVERSE, thrust_max, PAIRS)
    achieved = B @ forces
    ideal = B_INVERSE @ tau
    for motors, dofs in zip(PAIR_MOTORS, PAIR_DOFS):
        demand, got = tau[list(dofs)], achieved[list(dofs)]
        largest = np.max(np.abs(ideal[list(motors)]))
        a = thrust_max / largest if largest > thrust_max else 1.0
        np.testing.assert_allclose(got, a * demand, rtol=1e-9, atol=1e-9 * (1.0 + np.linalg.norm(demand)))
        if largest > thrust_max:
            assert np.max(np.abs(forces[list(motors)])) == pytest.approx(thrust_max, rel=1e-12)


def test_pairs_keeps_the_surge_and_the_turn_while_the_heave_pair_saturates() -> None:
    """The paper's start: a dive beyond the heave pair, forward and a yaw moment within
    the surge pair.  ``scale`` cuts all of it by the heave pair's a; ``pairs`` only the dive."""
    tau = np.zeros(6)
    tau[0], tau[5], tau[2] = 150.0, 20.0, 400.0      # surge 150 N, yaw 20 N.m, heave 400 N
    paired = B @ allocate(tau, B_INVERSE, THRUST_MAX, PAIRS)
    assert paired[0] == pytest.approx(150.0) and paired[5] == pytest.approx(20.0)
    assert paired[2] == pytest.approx(2 * THRUST_MAX)
    scaled = B @ allocate(tau, B_INVERSE, THRUST_MAX, SCALE)
    assert scaled[0] == pytest.approx(150.0 * 2 * THRUST_MAX / 400.0)


def test_the_groups_come_from_the_allocation_matrix() -> None:
    """Subjugator's three pairs; a matrix that couples every motor is one group (``scale``)."""
    from subjugator.fmus.controller.allocation import sliding_law_kernel
    assert list(sliding_law_kernel.motor_groups(B_INVERSE)) == [0, 0, 2, 2, 4, 4]
    coupled = B_INVERSE.copy()
    coupled[:, 0] = 1.0
    assert list(sliding_law_kernel.motor_groups(coupled)) == [0] * 6
    tau = np.array([900.0, 10.0, -5.0, 3.0, 2.0, 1.0])
    np.testing.assert_array_equal(allocate(tau, coupled, THRUST_MAX, PAIRS), allocate(tau, coupled, THRUST_MAX, SCALE))


@PROPERTY
@given(wrench, limit)
def test_clip_is_each_motor_clipped_on_its_own(tau, thrust_max) -> None:
    np.testing.assert_array_equal(allocate(tau, B_INVERSE, thrust_max, CLIP),
                                  np.clip(B_INVERSE @ tau, -thrust_max, thrust_max))


def test_clip_loses_the_yaw_moment_that_the_other_modes_keep() -> None:
    """The issue's case: forward and a yaw moment, both surge motors beyond 107 N."""
    tau = np.zeros(6)
    tau[0], tau[5] = 400.0, 30.0                 # 400 N surge, 30 N.m yaw: f_xL 241, f_xR 159
    clipped = B @ allocate(tau, B_INVERSE, THRUST_MAX, CLIP)
    assert clipped[5] == pytest.approx(0.0)      # both at +107: no yaw moment at all
    scaled = B @ allocate(tau, B_INVERSE, THRUST_MAX, SCALE)
    assert scaled[5] / scaled[0] == pytest.approx(30.0 / 400.0)
    first = B @ allocate(tau, B_INVERSE, THRUST_MAX, MOMENTS_FIRST)
    assert first[5] == pytest.approx(30.0)
    assert first[0] == pytest.approx(2 * (THRUST_MAX - 30.0 / NOMINAL.width))


@pytest.mark.parametrize("mode", [5, -1, 1.5, True, "scale"])
def test_an_unknown_mode_is_refused_with_the_values(mode) -> None:
    with pytest.raises((ValueError, TypeError), match="allocation mode|expected"):
        check_mode(mode)


def test_the_stateless_allocate_refuses_the_qp() -> None:
    """The QP keeps a warm-started solver, so it is an Allocator, never a free call."""
    with pytest.raises(ValueError, match="Allocator"):
        allocate(np.zeros(6), B_INVERSE, THRUST_MAX, QP)


def test_the_kernel_refuses_an_unknown_mode_too() -> None:
    from subjugator.fmus.controller.allocation import sliding_law_kernel
    with pytest.raises(ValueError, match="allocation mode = 7"):
        sliding_law_kernel.allocate(np.zeros(6), B_INVERSE, THRUST_MAX, 7)


@pytest.mark.parametrize("mode", sorted(KERNEL_MODES))
def test_the_pd_allocates_with_the_shared_code(mode) -> None:
    """Both laws use the same allocation: the PD's forces are allocate(tau) of its tau."""
    geometry = replace(NOMINAL)
    law = PDController(PDGains(np.array(KP), np.array(KD)), geometry.length, geometry.width,
                       THRUST_MAX, mode)
    state = np.zeros(12)
    pose_d = np.array([6.0, 0.0, 4.0, 0.0, 0.0, 1.5])
    forces, s = law.compute(state, pose_d, np.zeros(6), np.zeros(6))
    tau = -np.array(KD) * s                      # tau = -K_d s (pd_law.py)
    np.testing.assert_allclose(forces, allocate(tau, B_INVERSE, THRUST_MAX, mode), atol=1e-9)
