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

from fmus.common.vehicle import NOMINAL, THRUST_MAX, allocation_matrix
from fmus.controller.allocation import CLIP, MODES, MOMENTS_FIRST, SCALE, allocate, check_mode
from fmus.controller.pd_law import KD, KP, PDController, PDGains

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
@given(wrench, limit, st.sampled_from(sorted(MODES)))
def test_no_motor_exceeds_the_limit(tau, thrust_max, mode) -> None:
    forces = allocate(tau, B_INVERSE, thrust_max, mode)
    assert np.all(np.abs(forces) <= thrust_max)


@PROPERTY
@given(wrench, st.sampled_from(sorted(MODES)))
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
        assert -1e-12 <= a <= 1.0 + 1e-12
        if np.max(np.abs(B_INVERSE @ tau)) > thrust_max:    # cut: some motor is at its limit
            assert a < 1.0
            assert np.max(np.abs(forces)) == pytest.approx(thrust_max, rel=1e-9)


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


@pytest.mark.parametrize("mode", [3, -1, 1.5, True, "scale"])
def test_an_unknown_mode_is_refused_with_the_values(mode) -> None:
    with pytest.raises((ValueError, TypeError), match="allocation mode|expected"):
        check_mode(mode)


def test_the_kernel_refuses_an_unknown_mode_too() -> None:
    from fmus.controller.allocation import sliding_law_kernel
    with pytest.raises(ValueError, match="allocation mode = 7"):
        sliding_law_kernel.allocate(np.zeros(6), B_INVERSE, THRUST_MAX, 7)


@pytest.mark.parametrize("mode", sorted(MODES))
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
