"""Kinematics of eqs 3-6: R123, the Euler-rate map T, their derivatives, the
pitch singularity and angle wrapping.

Expected values come from independent constructions (elementary rotations,
Rodrigues' formula, finite differences), never from the code under test.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from subjugator.fmus.common import kinematics
from subjugator.fmus.common.kinematics import (KinematicSingularity, euler_rate_map, euler_rate_map_inverse,
                                    euler_rate_map_inverse_dot, pose_rate, pose_rate_jacobian,
                                    rotation_body_to_ned, wrap_angle)

RNG_SEED = 20240607
#: Pitch stays this far (rad) from +-90 deg in random samples, so T is well conditioned.
PITCH_LIMIT = math.radians(80.0)


# --------------------------------------------------------------------------- helpers
def rot_x(a: float) -> np.ndarray:
    """Elementary rotation about x (roll), active, right-handed."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    """Elementary rotation about y (pitch)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    """Elementary rotation about z (yaw)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def skew(w: np.ndarray) -> np.ndarray:
    """S(w), the cross-product matrix: S(w) v = w x v."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rodrigues(w: np.ndarray, dt: float) -> np.ndarray:
    """expm(S(w) dt) by Rodrigues' formula (exact rotation by |w| dt about w)."""
    angle = float(np.linalg.norm(w)) * dt
    if angle == 0.0:
        return np.eye(3)
    k = skew(np.asarray(w) / np.linalg.norm(w))
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def euler_zyx(r: np.ndarray) -> np.ndarray:
    """[phi theta psi] of R = Rz(psi) Ry(theta) Rx(phi), valid away from |theta| = 90 deg."""
    theta = -math.asin(max(-1.0, min(1.0, r[2, 0])))
    phi = math.atan2(r[2, 1], r[2, 2])
    psi = math.atan2(r[1, 0], r[0, 0])
    return np.array([phi, theta, psi])


def random_angles(rng: np.random.Generator) -> tuple[float, float, float]:
    """Roll and yaw anywhere, pitch within PITCH_LIMIT of level."""
    return (float(rng.uniform(-math.pi, math.pi)), float(rng.uniform(-PITCH_LIMIT, PITCH_LIMIT)),
            float(rng.uniform(-math.pi, math.pi)))


def angle_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a - b mapped to (-pi, pi], computed without the code under test."""
    d = np.asarray(a) - np.asarray(b)
    return np.arctan2(np.sin(d), np.cos(d))


# ------------------------------------------------------------------------------- R123
def test_rotation_is_proper_orthonormal() -> None:
    """R123 must be a rotation: R'R = I and det R = +1 (no reflection, no scaling)."""
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(200):
        phi = rng.uniform(-math.pi, math.pi)
        theta = rng.uniform(-math.pi / 2, math.pi / 2)   # R123 itself is regular at +-90 deg
        psi = rng.uniform(-math.pi, math.pi)
        r = rotation_body_to_ned(phi, theta, psi)
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-14)
        assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-13)


def test_rotation_is_zyx_composition() -> None:
    """Eq 4 is the zyx (yaw-pitch-roll) convention: R123 = Rz(psi) Ry(theta) Rx(phi)."""
    rng = np.random.default_rng(RNG_SEED + 1)
    for _ in range(200):
        phi, theta, psi = random_angles(rng)
        expected = rot_z(psi) @ rot_y(theta) @ rot_x(phi)
        np.testing.assert_allclose(rotation_body_to_ned(phi, theta, psi), expected, atol=1e-14)


def test_rotation_maps_body_axes_as_ned_expects() -> None:
    """Heading 90 deg (east) turns body x (bow) into NED east; pitch nose-up by
    theta > 0 moves the bow upward, i.e. to negative NED z (down is +z)."""
    np.testing.assert_allclose(rotation_body_to_ned(0.0, 0.0, math.pi / 2) @ [1, 0, 0],
                               [0, 1, 0], atol=1e-15)
    bow = rotation_body_to_ned(0.0, 0.3, 0.0) @ [1.0, 0.0, 0.0]
    np.testing.assert_allclose(bow, [math.cos(0.3), 0.0, -math.sin(0.3)], atol=1e-15)


# ---------------------------------------------------------------------------------- T
def test_euler_rate_map_matches_finite_difference_of_rotation() -> None:
    """T (eq 5) must give the Euler-angle rates of a body turning at omega.

    The rotation is propagated exactly, R(t +- dt) = R(t) expm(S(omega) (+-dt))
    (body rates act on the right), the zyx angles are extracted, and their
    central difference is compared with T omega.
    """
    rng = np.random.default_rng(RNG_SEED + 2)
    dt = 1e-5
    for _ in range(200):
        phi, theta, psi = random_angles(rng)
        omega = rng.uniform(-1.0, 1.0, 3)
        r0 = rotation_body_to_ned(phi, theta, psi)
        forward = euler_zyx(r0 @ rodrigues(omega, dt))
        backward = euler_zyx(r0 @ rodrigues(omega, -dt))
        numeric = angle_difference(forward, backward) / (2.0 * dt)
        analytic = euler_rate_map(phi, theta) @ omega
        scale = max(1.0, float(np.linalg.norm(analytic)))
        np.testing.assert_allclose(analytic, numeric, rtol=0, atol=1e-6 * scale)


def test_euler_rate_map_times_inverse_is_identity() -> None:
    """T^-1 must invert T everywhere T is regular (both orders)."""
    rng = np.random.default_rng(RNG_SEED + 3)
    for _ in range(200):
        phi, theta, _ = random_angles(rng)
        t, t_inv = euler_rate_map(phi, theta), euler_rate_map_inverse(phi, theta)
        np.testing.assert_allclose(t @ t_inv, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(t_inv @ t, np.eye(3), atol=1e-12)


def test_euler_rate_map_inverse_is_regular_at_ninety_degrees_pitch() -> None:
    """T^-1 has no 1/cos: at pitch 90 deg it is finite, with det = cos(theta) = 0."""
    t_inv = euler_rate_map_inverse(0.2, math.pi / 2)
    assert np.all(np.isfinite(t_inv))
    assert abs(np.linalg.det(t_inv)) < 1e-15


def test_euler_rate_map_inverse_dot_matches_finite_difference() -> None:
    """d/dt T^-1 by the chain rule must equal the time derivative of T^-1
    along phi(t) = phi + phi_dot t, theta(t) = theta + theta_dot t."""
    rng = np.random.default_rng(RNG_SEED + 4)
    h = 1e-6
    for _ in range(200):
        phi, theta, _ = random_angles(rng)
        phi_dot, theta_dot = rng.uniform(-2.0, 2.0, 2)
        numeric = (euler_rate_map_inverse(phi + phi_dot * h, theta + theta_dot * h)
                   - euler_rate_map_inverse(phi - phi_dot * h, theta - theta_dot * h)) / (2 * h)
        analytic = euler_rate_map_inverse_dot(phi, theta, phi_dot, theta_dot)
        np.testing.assert_allclose(analytic, numeric, rtol=0, atol=1e-8)


# ------------------------------------------------------------------- eq 3 and its A
def test_pose_rate_is_block_diagonal_map() -> None:
    """Eq 3: eta_dot = diag(R123, T) nu, assembled here from the elementary rotations."""
    rng = np.random.default_rng(RNG_SEED + 5)
    for _ in range(50):
        phi, theta, psi = random_angles(rng)
        eta = np.array([*rng.normal(size=3), phi, theta, psi])
        nu = rng.normal(size=6)
        r = rot_z(psi) @ rot_y(theta) @ rot_x(phi)
        np.testing.assert_allclose(pose_rate(eta, nu)[:3], r @ nu[:3], atol=1e-13)
        # Euler rates by the inverse map, independently: T^-1 eta_dot_ang = omega.
        np.testing.assert_allclose(euler_rate_map_inverse(phi, theta) @ pose_rate(eta, nu)[3:],
                                   nu[3:], atol=1e-12)


def test_pose_rate_jacobian_matches_central_differences() -> None:
    """The analytic d(eta_dot)/d(eta) (the EKF's A block) must equal central differences."""
    rng = np.random.default_rng(RNG_SEED + 6)
    h = 1e-6
    for _ in range(100):
        phi, theta, psi = random_angles(rng)
        eta = np.array([*rng.normal(scale=5.0, size=3), phi, theta, psi])
        nu = rng.uniform(-1.5, 1.5, 6)
        numeric = np.empty((6, 6))
        for j in range(6):
            step = np.zeros(6)
            step[j] = h
            numeric[:, j] = (pose_rate(eta + step, nu) - pose_rate(eta - step, nu)) / (2 * h)
        analytic = pose_rate_jacobian(eta, nu)
        scale = max(1.0, float(np.abs(numeric).max()))
        np.testing.assert_allclose(analytic, numeric, rtol=0, atol=1e-7 * scale)


# ------------------------------------------------------------------------ singularity
@pytest.mark.parametrize("theta", [math.pi / 2, -math.pi / 2, math.pi / 2 - 1e-3,
                                   -math.pi / 2 + 5e-3, math.radians(89.9)])
def test_singularity_is_reported_near_vertical_pitch(theta: float) -> None:
    """Near pitch +-90 deg T would divide by ~0: a KinematicSingularity naming the
    pitch in degrees must be raised instead of returning huge or inf values."""
    for call in (lambda: euler_rate_map(0.1, theta),
                 lambda: pose_rate(np.array([0, 0, 0, 0.1, theta, 0.2]), np.ones(6)),
                 lambda: pose_rate_jacobian(np.array([0, 0, 0, 0.1, theta, 0.2]), np.ones(6))):
        with pytest.raises(KinematicSingularity) as info:
            call()
        message = str(info.value)
        assert "pitch" in message and "deg" in message
        numbers = [float(n) for n in re.findall(r"-?\d+\.\d+", message)]
        assert any(abs(n - math.degrees(theta)) < 1e-2 for n in numbers), message  # pitch in deg


def test_singularity_is_an_arithmetic_error() -> None:
    """Callers may catch it as ArithmeticError (it is a numerical breakdown)."""
    assert issubclass(KinematicSingularity, ArithmeticError)


def test_no_singularity_at_steep_but_regular_pitch() -> None:
    """At 89 deg (cos = 0.0175, above the 1e-2 threshold) T must still be returned and finite."""
    theta = math.radians(89.0)
    assert math.cos(theta) > kinematics.COS_PITCH_MIN
    t = euler_rate_map(0.3, theta)
    assert np.all(np.isfinite(t))
    np.testing.assert_allclose(t @ euler_rate_map_inverse(0.3, theta), np.eye(3), atol=1e-10)


# ------------------------------------------------------------------------- wrap_angle
def test_wrap_angle_range_and_congruence() -> None:
    """wrap_angle must land in [-pi, pi) and differ from its input by a multiple of 2 pi."""
    rng = np.random.default_rng(RNG_SEED + 7)
    angles = np.concatenate((rng.uniform(-100.0, 100.0, 10_000),
                             np.arange(-7, 8) * math.pi, [0.0, 1e-300, -1e-300]))
    wrapped = np.asarray(wrap_angle(angles))
    assert np.all(wrapped >= -math.pi) and np.all(wrapped < math.pi)
    turns = (angles - wrapped) / (2 * math.pi)
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-12)


def test_wrap_angle_fixed_points_and_boundary() -> None:
    """Angles already inside (-pi, pi) are unchanged; pi itself maps to -pi (half-open)."""
    inside = np.linspace(-3.0, 3.0, 61)
    np.testing.assert_allclose(wrap_angle(inside), inside, atol=1e-15)
    assert float(wrap_angle(math.pi)) == pytest.approx(-math.pi)
    assert float(wrap_angle(-math.pi)) == pytest.approx(-math.pi)
    assert float(wrap_angle(3 * math.pi / 2)) == pytest.approx(-math.pi / 2)


def test_wrap_angle_half_open_at_float_edge() -> None:
    """The [-pi, pi) contract must hold for the float just below -pi too: (a + pi)
    is then a tiny negative number whose remainder mod 2 pi rounds up to 2 pi."""
    below = float(np.nextafter(-math.pi, -math.inf))
    wrapped = float(wrap_angle(below))
    assert -math.pi <= wrapped < math.pi, f"wrap_angle({below!r}) = {wrapped!r}"
