"""Slotine's sliding-mode controller for Subjugator, eqs 17-33.

The paper's equations are partly garbled in print; docs/equations.md maps
each to what is computed here.  In short, with the pose error in the world
frame e = eta - eta_d and J = diag(R123, T) of eq 3:

* pose error in the body frame    x_b = J^-1(eta) e                (eq 19's "rotated" x)
* velocity error                  q~  = nu - J^-1(eta) eta_d_dot   (eq 19's q~)
* sliding surface                 s   = q~ + Lambda x_b            (eq 19)
* reference velocity              q_r = nu - s, and its rate a_r
* equivalent control              tau^ = M^ a_r + C^(nu) nu         (eq 20)
* switching gain                  K   = F + eta, F >= |M~ a_r + C~ nu|  (eq 31)
* control                         tau = tau^ - K sat(s / phi)       (eqs 21-22)
* motor forces                    f   = sat_107(B^-1 tau)           (eq 14)

With the nominal model M^, C^ and the true one M = M^ + M~, the Lyapunov
function V = s' M s / 2 (eq 23) then decreases as in eq 33.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..common.kinematics import (Rows, _euler_rate_rows, _matvec3, _rotation_rows,
                                 euler_rate_map_inverse, euler_rate_map_inverse_dot, wrap_angle)
from ..common.vehicle import VehicleDynamics, VehicleParameters, saturate

#: Default gains, chosen once here.  Translation: tuned for the best ITAE at
#: hydro_scale 1 on the paper's scenario, as the paper did ("optimized by hand
#: to achieve the best ITAE"), by `subjugator sweep` over lambda 0.5-4 and phi
#: 0.01-0.1 (results/robustness/smc_tuning*/): lambda 2, phi 0.02 gives ITAE
#: 669 m s^2 against 710 for lambda 0.5, phi 0.1; lambda 4 settles late
#: (12 s); phi 0.01 gains 0.3 % for twice the thrust variation.  Rotation:
#: lambda 1 and phi 0.1, not tuned (the heading error is small once reached).
#: Lambda, 1/s: bandwidth of the sliding surface, pose error decays as exp(-lambda t).
LAMBDA = (2.0, 2.0, 2.0, 1.0, 1.0, 1.0)
#: eta of eq 31, N (u v w) and N.m (p q r): the guaranteed rate of reaching s = 0.
ETA = (20.0, 20.0, 20.0, 5.0, 5.0, 5.0)
#: Boundary-layer thickness phi of eq 21, m/s (u v w) and rad/s (p q r); 0 is sgn.
#: Inside the layer the tracking error is bounded by phi / lambda (Slotine and
#: Li 1991, section 7.2): 1 cm here.
PHI = (0.02, 0.02, 0.02, 0.1, 0.1, 0.1)
#: Bound on |true/nominal - 1| of the hydrodynamic terms that K must cover
#: (eq 31).  3 covers true hydrodynamics from 0 to 4 times nominal, the
#: range of the paper's Figures 8-9.
UNCERTAINTY_BOUND = 3.0


def saturation(a: np.ndarray) -> np.ndarray:
    """sat of eq 22: a inside the unit interval, sgn(a) outside."""
    return np.clip(a, -1.0, 1.0)


def _switch(s: float, phi: float) -> float:
    """sat(s / phi) of eq 21 for one DOF, phi = 0 meaning sgn(s) (with sgn(0) = 0)."""
    if phi > 0.0:
        return min(max(s / phi, -1.0), 1.0)          # sat of eq 22
    return float((s > 0.0) - (s < 0.0))


def switching(s: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """sat(s / phi) of eq 21, with phi = 0 meaning the sign function."""
    return np.array([_switch(a, b) for a, b in zip(np.asarray(s, float).tolist(),
                                                   np.asarray(phi, float).tolist())])


def _cross(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float]:
    """a x b of two 3-vectors in scalar arithmetic (np.cross costs ~40 us a call here)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _transpose(m: Rows) -> Rows:
    return tuple(zip(*m))


@dataclass(frozen=True)
class BodyFrameErrors:
    """The tracking errors of one instant in the body frame (eq 19's x_b and q~)."""

    pose: np.ndarray        # x_b = J^-1(eta) (eta - eta_d), m and rad
    pose_dot: np.ndarray    # d x_b / dt, m/s and rad/s
    velocity: np.ndarray    # q~ = nu - nu_d, m/s and rad/s
    nu_d_dot: np.ndarray    # d nu_d / dt, m/s^2 and rad/s^2


def body_frame_error_lists(state: Sequence[float], pose_d: Sequence[float],
                           rate_d: Sequence[float], acceleration_d: Sequence[float]
                           ) -> tuple[list[float], list[float], list[float], list[float]]:
    """:func:`body_frame_errors` on plain floats (pose, pose_dot, velocity,
    nu_d_dot, each a list of six): the 3x3 products of J^-1 are a few
    multiplications each, which numpy's per-call overhead would dwarf."""
    nu, eta = state[:6], state[6:]
    phi_, theta, psi = eta[3], eta[4], eta[5]
    rotation_t = _transpose(_rotation_rows(phi_, theta, psi))      # R123' (eq 4)
    t_inverse = euler_rate_map_inverse(phi_, theta).tolist()       # T^-1 (eq 5)
    omega = nu[3:]

    linear_error = [eta[i] - pose_d[i] for i in range(3)]
    angle_error = [wrap_angle(eta[i] - pose_d[i]) for i in range(3, 6)]
    euler_rates = _matvec3(_euler_rate_rows(phi_, theta), omega)  # T omega (eq 3)
    t_inverse_dot = euler_rate_map_inverse_dot(phi_, theta, euler_rates[0], euler_rates[1]).tolist()

    # Pose error, desired velocity and its rate, all in the body frame (J^-1 of eq 3).
    linear_pose_error = _matvec3(rotation_t, linear_error)
    pose_error = [*linear_pose_error, *_matvec3(t_inverse, angle_error)]
    desired_linear = _matvec3(rotation_t, rate_d[:3])
    nu_d = [*desired_linear, *_matvec3(t_inverse, rate_d[3:])]
    # d/dt (R' a) = R' a_dot - omega x (R' a), d/dt (T^-1 b) = T^-1 b_dot + (d T^-1/dt) b.
    linear_rate = _matvec3(rotation_t, acceleration_d[:3])
    linear_transport = _cross(omega, desired_linear)
    angular_rate = _matvec3(t_inverse, acceleration_d[3:])
    angular_transport = _matvec3(t_inverse_dot, rate_d[3:])
    nu_d_dot = [linear_rate[i] - linear_transport[i] for i in range(3)] + [
        angular_rate[i] + angular_transport[i] for i in range(3)]
    velocity_error = [nu[i] - nu_d[i] for i in range(6)]
    pose_transport = _cross(omega, linear_pose_error)
    angle_transport = _matvec3(t_inverse_dot, angle_error)
    pose_error_dot = [velocity_error[i] - pose_transport[i] for i in range(3)] + [
        velocity_error[i + 3] + angle_transport[i] for i in range(3)]
    return pose_error, pose_error_dot, velocity_error, nu_d_dot


def body_frame_errors(state: np.ndarray, pose_d: np.ndarray, rate_d: np.ndarray,
                      acceleration_d: np.ndarray) -> BodyFrameErrors:
    """Pose error rotated into the body frame by J^-1 of eq 3, its exact rate
    from the fed-back velocities (no numerical differentiation of noisy
    signals), the velocity error and the desired body acceleration.  Shared
    by every controller law (sliding mode here, PD in pd.py)."""
    lists = body_frame_error_lists(*(np.asarray(v, float).tolist()
                                     for v in (state, pose_d, rate_d, acceleration_d)))
    return BodyFrameErrors(*(np.array(v) for v in lists))


@dataclass(frozen=True)
class SlidingModeGains:
    lam: np.ndarray          # 1/s
    eta: np.ndarray          # N, N.m
    phi: np.ndarray          # m/s, rad/s
    uncertainty_bound: float  # 1


class SlidingModeController:
    """The control law, free of FMI, so that hil-serve and tests can run it directly."""

    def __init__(self, nominal: VehicleParameters, gains: SlidingModeGains) -> None:
        self.model = VehicleDynamics(nominal)
        self.gains = gains
        self.thrust_max = nominal.thrust_max
        # Per-DOF constants as plain floats for the scalar evaluation in compute().
        self._per_dof = list(zip(*(np.asarray(v, float).tolist() for v in (
            gains.lam, gains.eta, gains.phi, self.model.mass_diagonal, self.model.added_mass,
            self.model.drag))))

    def compute(self, state: np.ndarray, pose_d: np.ndarray, rate_d: np.ndarray,
                acceleration_d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Motor forces (N) and the sliding variable s for one instant; eqs 19-22
        are evaluated DOF by DOF on plain floats (M and C are diagonal)."""
        state = np.asarray(state, float).tolist()
        pose_error, pose_error_dot, velocity_error, nu_d_dot = body_frame_error_lists(
            state, *(np.asarray(v, float).tolist() for v in (pose_d, rate_d, acceleration_d)))
        bound_factor = self.gains.uncertainty_bound
        s, tau = [], []
        for i, (lam, eta, phi, mass, added_mass, drag_coefficient) in enumerate(self._per_dof):
            nu = state[i]
            s_i = velocity_error[i] + lam * pose_error[i]                      # eq 19
            reference_acceleration = nu_d_dot[i] - lam * pose_error_dot[i]
            drag = drag_coefficient * abs(nu) * nu
            tau_equivalent = mass * reference_acceleration + drag              # eq 20
            bound = bound_factor * (abs(added_mass * reference_acceleration) + abs(drag))  # F, eq 31
            gain = bound + eta                                                 # K, eq 31
            tau.append(tau_equivalent - gain * _switch(s_i, phi))             # eq 21
            s.append(s_i)
        forces = saturate(self.model.tau_to_thrust(np.array(tau)), self.thrust_max)  # eq 14
        return forces, np.array(s)
