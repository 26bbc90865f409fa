"""Rigid-body kinematics of the paper, eqs 3-6, with the NED world frame.

The pose is eta = [x y z phi theta psi] (world, NED) and the body velocity
nu = [u v w p q r]; eq 3 is eta_dot = J(eta) nu with J = diag(R123, T).
"""
from __future__ import annotations

import numpy as np

#: |cos(theta)| below which T (eq 5) is treated as singular (pitch within
#: about 0.57 deg of +-90 deg).  Callers report an error instead of dividing.
COS_PITCH_MIN = 1e-2


class KinematicSingularity(ArithmeticError):
    """Pitch too close to +-90 deg: the Euler-angle rate map T (eq 5) blows up."""


def wrap_angle(angle):
    """Map an angle (or array of angles) to [-pi, pi); angles already there are kept exactly.

    The modulo alone can round a value just below -pi up to +pi, and move a
    value just below +pi to -pi: both are mended here.
    """
    angle = np.asarray(angle, dtype=float)
    wrapped = np.mod(angle + np.pi, 2.0 * np.pi) - np.pi
    wrapped = np.where(wrapped >= np.pi, wrapped - 2.0 * np.pi, wrapped)
    return np.where((angle >= -np.pi) & (angle < np.pi), angle, wrapped)


def rotation_body_to_ned(phi: float, theta: float, psi: float) -> np.ndarray:
    """R123 of eq 4: body-frame vectors to the NED world frame (zyx convention)."""
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    cpsi, spsi = np.cos(psi), np.sin(psi)
    return np.array([
        [cpsi * cth, cpsi * sth * sphi - spsi * cphi, spsi * sphi + cpsi * cphi * sth],
        [spsi * cth, cpsi * cphi + sphi * sth * spsi, sth * spsi * cphi - cpsi * sphi],
        [-sth, cth * sphi, cth * cphi],
    ])


def _check_pitch(cth: float, theta: float) -> None:
    if abs(cth) < COS_PITCH_MIN:
        margin = 90.0 - np.degrees(np.arccos(COS_PITCH_MIN))
        raise KinematicSingularity(
            f"pitch = {np.degrees(theta):.3f} deg is within {margin:.2f} deg of "
            "+-90 deg, where the Euler-angle rate map T (eq 5) is singular")


def euler_rate_map(phi: float, theta: float) -> np.ndarray:
    """T of eq 5: body rates [p q r] to Euler-angle rates [phi_dot theta_dot psi_dot]."""
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    _check_pitch(cth, theta)
    tth = sth / cth
    return np.array([
        [1.0, sphi * tth, cphi * tth],
        [0.0, cphi, -sphi],
        [0.0, sphi / cth, cphi / cth],
    ])


def euler_rate_map_inverse(phi: float, theta: float) -> np.ndarray:
    """T^-1: Euler-angle rates to body rates.  Regular everywhere (no 1/cos)."""
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    return np.array([
        [1.0, 0.0, -sth],
        [0.0, cphi, sphi * cth],
        [0.0, -sphi, cphi * cth],
    ])


def euler_rate_map_inverse_dot(phi: float, theta: float,
                               phi_dot: float, theta_dot: float) -> np.ndarray:
    """d/dt T^-1(phi, theta), by the chain rule; used by the SMC's reference rate."""
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    d_dphi = np.array([[0.0, 0.0, 0.0],
                       [0.0, -sphi, cphi * cth],
                       [0.0, -cphi, -sphi * cth]])
    d_dtheta = np.array([[0.0, 0.0, -cth],
                         [0.0, 0.0, -sphi * sth],
                         [0.0, 0.0, -cphi * sth]])
    return d_dphi * phi_dot + d_dtheta * theta_dot


def pose_rate(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Eq 3: eta_dot = diag(R123, T) nu."""
    phi, theta, psi = eta[3], eta[4], eta[5]
    out = np.empty(6)
    out[:3] = rotation_body_to_ned(phi, theta, psi) @ nu[:3]
    out[3:] = euler_rate_map(phi, theta) @ nu[3:]
    return out


def pose_rate_jacobian(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """d(eta_dot)/d(eta) of eq 3, analytic; the EKF's A matrix (eq 39) needs it.

    Columns 0-2 are zero (the map does not depend on position).  The angle
    columns come from differentiating R123 and T element by element.
    """
    phi, theta, psi = eta[3], eta[4], eta[5]
    u, v, w, p, q, r = nu
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    cpsi, spsi = np.cos(psi), np.sin(psi)
    _check_pitch(cth, theta)
    tth = sth / cth
    sec2 = 1.0 / cth ** 2

    jac = np.zeros((6, 6))
    # Position rate R123 @ [u v w], derivative with respect to phi, theta, psi.
    dR_dphi = np.array([
        [0.0, cpsi * sth * cphi + spsi * sphi, spsi * cphi - cpsi * sphi * sth],
        [0.0, -cpsi * sphi + cphi * sth * spsi, -sth * spsi * sphi - cpsi * cphi],
        [0.0, cth * cphi, -cth * sphi],
    ])
    dR_dtheta = np.array([
        [-cpsi * sth, cpsi * cth * sphi, cpsi * cphi * cth],
        [-spsi * sth, sphi * cth * spsi, cth * spsi * cphi],
        [-cth, -sth * sphi, -sth * cphi],
    ])
    dR_dpsi = np.array([
        [-spsi * cth, -spsi * sth * sphi - cpsi * cphi, cpsi * sphi - spsi * cphi * sth],
        [cpsi * cth, -spsi * cphi + sphi * sth * cpsi, sth * cpsi * cphi + spsi * sphi],
        [0.0, 0.0, 0.0],
    ])
    lin = np.array([u, v, w])
    jac[0:3, 3] = dR_dphi @ lin
    jac[0:3, 4] = dR_dtheta @ lin
    jac[0:3, 5] = dR_dpsi @ lin
    # Euler-angle rates T @ [p q r] (eq 5).
    jac[3, 3] = q * cphi * tth - r * sphi * tth
    jac[3, 4] = (q * sphi + r * cphi) * sec2
    jac[4, 3] = -q * sphi - r * cphi
    jac[5, 3] = (q * cphi - r * sphi) / cth
    jac[5, 4] = (q * sphi + r * cphi) * sth * sec2
    return jac
