"""Property-based tests (hypothesis) of the kinematics (eqs 3-5), the thruster
allocation (eq 14) and the motor saturation (IV.B), over the whole input space
rather than hand-picked points."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from subjugator.fmus.common.kinematics import (COS_PITCH_MIN, KinematicSingularity, euler_rate_map,
                                    euler_rate_map_inverse, pose_rate, pose_rate_jacobian,
                                    rotation_body_to_ned)
from subjugator.fmus.common.vehicle import NOMINAL, THRUST_MAX, VehicleDynamics, allocation_matrix, saturate

angle = st.floats(-math.pi, math.pi, allow_nan=False)
#: Pitch where T is regular: |cos(theta)| >= COS_PITCH_MIN.
REGULAR_PITCH = math.acos(COS_PITCH_MIN)
regular_pitch = st.floats(-REGULAR_PITCH, REGULAR_PITCH, allow_nan=False)
force = st.floats(-1e4, 1e4, allow_nan=False)
forces = st.lists(force, min_size=6, max_size=6).map(np.array)
PROPERTY = settings(max_examples=300, deadline=None)


@PROPERTY
@given(angle, angle, angle)
def test_rotation_is_orthonormal_with_determinant_one(phi, theta, psi) -> None:
    r = rotation_body_to_ned(phi, theta, psi)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-14)


@PROPERTY
@given(angle, regular_pitch, angle)
def test_j_times_j_inverse_is_identity(phi, theta, psi) -> None:
    """J = diag(R123, T) of eq 3; J^-1 = diag(R123', T^-1).  The error of T grows as 1/cos^2."""
    rotation = rotation_body_to_ned(phi, theta, psi)
    j = np.zeros((6, 6))
    j[:3, :3], j[3:, 3:] = rotation, euler_rate_map(phi, theta)
    j_inverse = np.zeros((6, 6))
    j_inverse[:3, :3], j_inverse[3:, 3:] = rotation.T, euler_rate_map_inverse(phi, theta)
    tolerance = 1e-14 / math.cos(theta) ** 2
    np.testing.assert_allclose(j @ j_inverse, np.eye(6), atol=tolerance)
    np.testing.assert_allclose(j_inverse @ j, np.eye(6), atol=tolerance)


@PROPERTY
@given(angle, angle)
def test_t_is_singular_only_near_ninety_degrees_pitch(phi, theta) -> None:
    near_vertical = abs(math.cos(theta)) < COS_PITCH_MIN
    eta = np.array([0.0, 0.0, 0.0, phi, theta, 0.0])
    nu = np.ones(6)
    if near_vertical:
        for call in (lambda: euler_rate_map(phi, theta), lambda: pose_rate(eta, nu),
                     lambda: pose_rate_jacobian(eta, nu)):
            with pytest.raises(KinematicSingularity, match=r"pitch = -?\d+\.\d{3} deg is within 0\.57 deg"):
                call()
    else:
        assert np.all(np.isfinite(euler_rate_map(phi, theta)))
        assert np.all(np.isfinite(pose_rate(eta, nu)))
        assert np.all(np.isfinite(pose_rate_jacobian(eta, nu)))


@PROPERTY
@given(angle, st.sampled_from([-1.0, 1.0]), st.floats(-0.5, 0.5))
def test_every_pitch_within_half_a_degree_of_vertical_is_refused(phi, sign, offset_deg) -> None:
    theta = sign * math.pi / 2 + math.radians(offset_deg)
    with pytest.raises(KinematicSingularity):
        euler_rate_map(phi, theta)


@PROPERTY
@given(angle, angle)
def test_t_inverse_is_regular_everywhere(phi, theta) -> None:
    """The controller's map (body rates from Euler rates) needs no 1/cos: no singularity."""
    t_inverse = euler_rate_map_inverse(phi, theta)
    assert np.all(np.isfinite(t_inverse))
    assert abs(np.linalg.det(t_inverse) - math.cos(theta)) < 1e-12     # det T^-1 = cos(theta)


@PROPERTY
@given(forces)
def test_allocation_inverse_recovers_the_motor_forces(f) -> None:
    """B^-1 B f = f (eq 14: B square and regular)."""
    dynamics = VehicleDynamics(NOMINAL)
    np.testing.assert_allclose(dynamics.tau_to_thrust(dynamics.thrust_to_tau(f)), f, atol=1e-9)
    tau = f
    np.testing.assert_allclose(dynamics.thrust_to_tau(dynamics.tau_to_thrust(tau)), tau, atol=1e-9)


@PROPERTY
@given(forces, st.floats(0.1, 5.0), st.floats(0.1, 5.0))
def test_allocation_is_invertible_for_any_positive_geometry(f, length, width) -> None:
    b = allocation_matrix(replace(NOMINAL, length=length, width=width))
    np.testing.assert_allclose(np.linalg.solve(b, b @ f), f, atol=1e-8 * (1.0 + np.abs(f).max()))


@PROPERTY
@given(forces, st.floats(1e-3, 1e4, allow_nan=False))
def test_saturation_bounds_every_motor_and_is_identity_inside(f, limit) -> None:
    out = saturate(f, limit)
    assert np.all(np.abs(out) <= limit)
    inside = np.abs(f) <= limit
    assert np.array_equal(out[inside], f[inside])                          # untouched, bit for bit
    assert np.array_equal(out[~inside], np.sign(f[~inside]) * limit)       # clipped to the limit
    assert np.array_equal(saturate(out, limit), out)                       # idempotent


@PROPERTY
@given(forces)
def test_paper_saturation_is_107_newtons(f) -> None:
    assert np.all(np.abs(saturate(f, THRUST_MAX)) <= 107.0)
