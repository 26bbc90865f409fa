"""Rigid-body kinematics of the paper, eqs 3-6, with the NED world frame.

The pose is eta = [x y z phi theta psi] (world, NED) and the body velocity
nu = [u v w p q r]; eq 3 is eta_dot = J(eta) nu with J = diag(R123, T).

The equations themselves are written once, in the kernel
fmus/common/rigid_body_kernel.py (compiled by Pythran where the build could); this
module is their numpy face for everything that is not a hot path (tests,
plots, the SMC's reference rate), and turns the kernel's ArithmeticError
near pitch +-90 deg into :class:`KinematicSingularity`.
"""
from __future__ import annotations

import math

import numpy as np

from . import rigid_body_kernel as _rigid_body_kernel_source
from .compiled import compiled_or_source, error_text

rigid_body_kernel = compiled_or_source(_rigid_body_kernel_source)

#: |cos(theta)| below which T (eq 5) is treated as singular (pitch within
#: about 0.57 deg of +-90 deg).  Callers report an error instead of dividing.
COS_PITCH_MIN = _rigid_body_kernel_source.COS_PITCH_MIN

TWO_PI = 2.0 * math.pi


class KinematicSingularity(ArithmeticError):
    """Pitch too close to +-90 deg: the Euler-angle rate map T (eq 5) blows up."""


def singular_pitch(error: ArithmeticError) -> ArithmeticError:
    """A kernel's arithmetic error as Python would word it: its plain
    ArithmeticError (the kernel's only deliberate one: pitch near +-90 deg) as
    a KinematicSingularity, any other of the same type, with the message a
    compiled kernel puts in parentheses unwrapped (compiled.error_text)."""
    text = error_text(error)
    return KinematicSingularity(text) if type(error) is ArithmeticError else type(error)(text)


def wrap_angle(angle):
    """Map an angle (or array of angles) to [-pi, pi) (rigid_body_kernel.wrap_angle).

    An array is wrapped by numpy with the same formula, including the one
    float just below -pi whose remainder rounds up to exactly 2 pi.
    """
    if isinstance(angle, (float, int)):
        return rigid_body_kernel.wrap_angle(float(angle))
    shifted = (np.asarray(angle) + np.pi) % TWO_PI
    return np.where(shifted >= TWO_PI, 0.0, shifted) - np.pi


def rotation_body_to_ned(phi: float, theta: float, psi: float) -> np.ndarray:
    """R123 of eq 4: body-frame vectors to the NED world frame (zyx convention)."""
    return np.array(rigid_body_kernel.rotation_rows(float(phi), float(theta), float(psi)))


def euler_rate_map(phi: float, theta: float) -> np.ndarray:
    """T of eq 5: body rates [p q r] to Euler-angle rates [phi_dot theta_dot psi_dot]."""
    try:
        return np.array(rigid_body_kernel.euler_rate_rows(float(phi), float(theta)))
    except ArithmeticError as error:
        raise singular_pitch(error) from None


def euler_rate_map_inverse(phi: float, theta: float) -> np.ndarray:
    """T^-1: Euler-angle rates to body rates.  Regular everywhere (no 1/cos)."""
    return np.array(rigid_body_kernel.euler_rate_inverse_rows(float(phi), float(theta)))


def euler_rate_map_inverse_dot(phi: float, theta: float,
                               phi_dot: float, theta_dot: float) -> np.ndarray:
    """d/dt T^-1(phi, theta), by the chain rule; used by the SMC's reference rate."""
    return np.array(rigid_body_kernel.euler_rate_inverse_dot_rows(float(phi), float(theta),
                                                           float(phi_dot), float(theta_dot)))


def pose_rate(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Eq 3: eta_dot = diag(R123, T) nu."""
    try:
        return rigid_body_kernel.pose_rate(np.ascontiguousarray(eta, float),
                                           np.ascontiguousarray(nu, float))
    except ArithmeticError as error:
        raise singular_pitch(error) from None


def pose_rate_jacobian(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """d(eta_dot)/d(eta) of eq 3, analytic; the EKF's A matrix (eq 39) needs it."""
    try:
        return rigid_body_kernel.pose_rate_jacobian(np.ascontiguousarray(eta, float),
                                                    np.ascontiguousarray(nu, float))
    except ArithmeticError as error:
        raise singular_pitch(error) from None
