"""Rigid-body kinematics of the paper, eqs 3-6, with the NED world frame.

The pose is eta = [x y z phi theta psi] (world, NED) and the body velocity
nu = [u v w p q r]; eq 3 is eta_dot = J(eta) nu with J = diag(R123, T).

The matrices are 3x3 and the vectors have three or six entries, so numpy's
per-call overhead would dominate every product here (a 3x3 @ 3 costs more
than the nine multiplications it does).  The functions therefore build each
matrix once as rows of plain floats (``_rotation_rows``, ``_euler_rate_rows``,
with the math module's scalar trigonometry) and multiply with
:func:`_matvec3`; the public functions return numpy arrays as before.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

#: |cos(theta)| below which T (eq 5) is treated as singular (pitch within
#: about 0.57 deg of +-90 deg).  Callers report an error instead of dividing.
COS_PITCH_MIN = 1e-2

TWO_PI = 2.0 * math.pi

Rows = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]


class KinematicSingularity(ArithmeticError):
    """Pitch too close to +-90 deg: the Euler-angle rate map T (eq 5) blows up."""


def wrap_angle(angle):
    """Map an angle (or array of angles) to [-pi, pi).

    (a + pi) mod 2 pi - pi; for a the float just below -pi, (a + pi) is a tiny
    negative number whose remainder rounds up to exactly 2 pi, which would
    give +pi, so that one case is mapped to -pi.  A scalar (Python or numpy
    float) is wrapped with scalar arithmetic, which gives the same bits as
    numpy's remainder at a fraction of its cost.
    """
    if isinstance(angle, (float, int)):
        shifted = (angle + math.pi) % TWO_PI
        return (0.0 if shifted >= TWO_PI else shifted) - math.pi
    shifted = (np.asarray(angle) + np.pi) % TWO_PI
    return np.where(shifted >= TWO_PI, 0.0, shifted) - np.pi


def _matvec3(m: Rows, v: Sequence[float]) -> tuple[float, float, float]:
    """m @ v for a 3x3 matrix given as rows and a 3-vector, in scalar arithmetic."""
    v0, v1, v2 = v
    return (m[0][0] * v0 + m[0][1] * v1 + m[0][2] * v2,
            m[1][0] * v0 + m[1][1] * v1 + m[1][2] * v2,
            m[2][0] * v0 + m[2][1] * v1 + m[2][2] * v2)


def _rotation_rows(phi: float, theta: float, psi: float) -> Rows:
    """The rows of R123 (eq 4)."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    return ((cpsi * cth, cpsi * sth * sphi - spsi * cphi, spsi * sphi + cpsi * cphi * sth),
            (spsi * cth, cpsi * cphi + sphi * sth * spsi, sth * spsi * cphi - cpsi * sphi),
            (-sth, cth * sphi, cth * cphi))


def rotation_body_to_ned(phi: float, theta: float, psi: float) -> np.ndarray:
    """R123 of eq 4: body-frame vectors to the NED world frame (zyx convention)."""
    return np.array(_rotation_rows(phi, theta, psi))


def _check_pitch(cth: float, theta: float) -> None:
    if abs(cth) < COS_PITCH_MIN:
        margin = 90.0 - math.degrees(math.acos(COS_PITCH_MIN))
        raise KinematicSingularity(
            f"pitch = {math.degrees(theta):.3f} deg is within {margin:.2f} deg of "
            "+-90 deg, where the Euler-angle rate map T (eq 5) is singular")


def _euler_rate_rows(phi: float, theta: float) -> Rows:
    """The rows of T (eq 5); raises KinematicSingularity near pitch +-90 deg."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    _check_pitch(cth, theta)
    tth = sth / cth
    return ((1.0, sphi * tth, cphi * tth),
            (0.0, cphi, -sphi),
            (0.0, sphi / cth, cphi / cth))


def euler_rate_map(phi: float, theta: float) -> np.ndarray:
    """T of eq 5: body rates [p q r] to Euler-angle rates [phi_dot theta_dot psi_dot]."""
    return np.array(_euler_rate_rows(phi, theta))


def euler_rate_map_inverse(phi: float, theta: float) -> np.ndarray:
    """T^-1: Euler-angle rates to body rates.  Regular everywhere (no 1/cos)."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    return np.array([
        [1.0, 0.0, -sth],
        [0.0, cphi, sphi * cth],
        [0.0, -sphi, cphi * cth],
    ])


def euler_rate_map_inverse_dot(phi: float, theta: float,
                               phi_dot: float, theta_dot: float) -> np.ndarray:
    """d/dt T^-1(phi, theta), by the chain rule; used by the SMC's reference rate."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    d_dphi = np.array([[0.0, 0.0, 0.0],
                       [0.0, -sphi, cphi * cth],
                       [0.0, -cphi, -sphi * cth]])
    d_dtheta = np.array([[0.0, 0.0, -cth],
                         [0.0, 0.0, -sphi * sth],
                         [0.0, 0.0, -cphi * sth]])
    return d_dphi * phi_dot + d_dtheta * theta_dot


def pose_rate_list(eta: Sequence[float], nu: Sequence[float]) -> list[float]:
    """Eq 3 on plain floats: [R123 [u v w] ; T [p q r]] as a list of six."""
    phi, theta, psi = eta[3], eta[4], eta[5]
    return [*_matvec3(_rotation_rows(phi, theta, psi), nu[0:3]),
            *_matvec3(_euler_rate_rows(phi, theta), nu[3:6])]


def pose_rate(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Eq 3: eta_dot = diag(R123, T) nu."""
    return np.array(pose_rate_list(np.asarray(eta, float).tolist(), np.asarray(nu, float).tolist()))


def pose_rate_jacobian(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """d(eta_dot)/d(eta) of eq 3, analytic; the EKF's A matrix (eq 39) needs it.

    Columns 0-2 are zero (the map does not depend on position).  The angle
    columns come from differentiating R123 and T element by element.
    """
    phi, theta, psi = np.asarray(eta, float)[3:6].tolist()
    u, v, w, p, q, r = np.asarray(nu, float).tolist()
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    _check_pitch(cth, theta)
    tth = sth / cth
    sec2 = 1.0 / cth ** 2

    # Position rate R123 @ [u v w], derivative with respect to phi, theta, psi.
    dR_dphi = ((0.0, cpsi * sth * cphi + spsi * sphi, spsi * cphi - cpsi * sphi * sth),
               (0.0, -cpsi * sphi + cphi * sth * spsi, -sth * spsi * sphi - cpsi * cphi),
               (0.0, cth * cphi, -cth * sphi))
    dR_dtheta = ((-cpsi * sth, cpsi * cth * sphi, cpsi * cphi * cth),
                 (-spsi * sth, sphi * cth * spsi, cth * spsi * cphi),
                 (-cth, -sth * sphi, -sth * cphi))
    dR_dpsi = ((-spsi * cth, -spsi * sth * sphi - cpsi * cphi, cpsi * sphi - spsi * cphi * sth),
               (cpsi * cth, -spsi * cphi + sphi * sth * cpsi, sth * cpsi * cphi + spsi * sphi),
               (0.0, 0.0, 0.0))
    lin = (u, v, w)
    d_phi, d_theta, d_psi = _matvec3(dR_dphi, lin), _matvec3(dR_dtheta, lin), _matvec3(dR_dpsi, lin)
    # Euler-angle rates T @ [p q r] (eq 5), derivative with respect to phi and theta.
    rate_phi_phi = q * cphi * tth - r * sphi * tth
    rate_phi_theta = (q * sphi + r * cphi) * sec2
    rate_theta_phi = -q * sphi - r * cphi
    rate_psi_phi = (q * cphi - r * sphi) / cth
    rate_psi_theta = (q * sphi + r * cphi) * sth * sec2
    return np.array([
        [0.0, 0.0, 0.0, d_phi[0], d_theta[0], d_psi[0]],
        [0.0, 0.0, 0.0, d_phi[1], d_theta[1], d_psi[1]],
        [0.0, 0.0, 0.0, d_phi[2], d_theta[2], d_psi[2]],
        [0.0, 0.0, 0.0, rate_phi_phi, rate_phi_theta, 0.0],
        [0.0, 0.0, 0.0, rate_theta_phi, 0.0, 0.0],
        [0.0, 0.0, 0.0, rate_psi_phi, rate_psi_theta, 0.0],
    ])
