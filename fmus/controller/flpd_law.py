"""A feedback-linearising cascaded PD: the nominal model cancelled, then two loops,
the pose loop asking the velocity loop for a velocity; free of FMI.  Its FMU, a
drop-in for the SMC's, is fmus/controller/flpd_fmu.py.

Feedback linearisation of the body-frame dynamics M nu_dot + D(nu) nu = tau
(Fossen 2011, Handbook of Marine Craft Hydrodynamics and Motion Control, section
12.1; the nominal model of paper eqs 9-11: diagonal M^ = rigid body plus added
mass, quadratic drag D^(nu) nu = d |nu| nu, the SMC's model), with the errors of
sliding_mode.body_frame_errors (x_b, its rate, q~ = nu - nu_d, nu_d_dot):

* pose loop (outer)      c = lim(-K_pos x_b), c_dot = d/dt c   (velocity correction;
                          lim: the linear part within ``speed`` m/s along its
                          direction, each rate within ``rate`` rad/s)
* velocity reference     nu_r = nu_d + c
* velocity loop (inner)  a = nu_d_dot + c_dot - K_vel (nu - nu_r)
* linearising control    tau = M^ a + D^(nu) nu
* motor forces           f = B^-1 tau within 107 N, the moments allocated first
                          (allocation.py's ``moments_first``: the turn is never
                          starved by a translation the motors cannot give)

With the nominal model exact and no saturation each axis is x_b'' + K_vel x_b' +
K_vel K_pos x_b = 0: natural frequency sqrt(K_pos K_vel), damping K_vel / (2
sqrt(K_pos K_vel)).  The s outputs carry the inner loop's error nu - nu_r (m/s,
rad/s), the counterpart of the SMC's sliding variable.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..common.vehicle import VehicleDynamics, VehicleParameters
from .allocation import MOMENTS_FIRST, Allocator, check_mode
from .sliding_mode import body_frame_errors, contract_inputs

#: Pose-loop gains K_pos, 1/s: the velocity asked per metre (radian) of pose error.
#: Linear 1.0 and angular 1.5 with the velocity loop's 4 and 6 give each axis a
#: natural frequency of 2 and 3 rad/s, critically damped.
K_POSE = (1.0, 1.0, 1.0, 1.5, 1.5, 1.5)
#: Velocity-loop gains K_vel, 1/s: the acceleration asked per m/s (rad/s) of velocity error.
K_VELOCITY = (4.0, 4.0, 4.0, 6.0, 6.0, 6.0)
#: Largest linear speed the pose loop asks for on the way to the path, m/s: the
#: vehicle's top speed ahead (1.02 m/s, sliding_mode.APPROACH_SPEED's note).
SPEED_LIMIT = 1.0
#: Largest angular rate the pose loop asks for, rad/s (a 90 deg turn in about 1.6 s).
RATE_LIMIT = 1.0
#: Moments first (allocation.py).
DEFAULT_ALLOCATION = MOMENTS_FIRST


@dataclass(frozen=True)
class CascadeGains:
    k_pose: np.ndarray          # 1/s
    k_velocity: np.ndarray      # 1/s
    speed_limit: float = SPEED_LIMIT   # m/s, 0 = no limit
    rate_limit: float = RATE_LIMIT     # rad/s, 0 = no limit


def limited(v: np.ndarray, v_dot: np.ndarray, limit: float) -> tuple[np.ndarray, np.ndarray]:
    """v scaled along its direction to |v| <= ``limit`` (0: no limit), and the rate of the
    scaled vector: d/dt (L v / |v|) = (L / |v|) (v_dot - v (v . v_dot) / |v|^2)."""
    norm = math.sqrt(float(v @ v))
    if limit <= 0.0 or norm <= limit:
        return v, v_dot
    return v * (limit / norm), (limit / norm) * (v_dot - v * (float(v @ v_dot) / (norm * norm)))


class CascadedPDController:
    """The law, free of FMI, so that tests can run it directly."""

    def __init__(self, nominal: VehicleParameters, gains: CascadeGains,
                 allocation: int = DEFAULT_ALLOCATION) -> None:
        model = VehicleDynamics(nominal)
        self.mass, self.drag = model.mass_diagonal, model.drag
        self.allocation_inverse = model.allocation_inverse
        self.thrust_max = float(nominal.thrust_max)
        self.gains = gains
        self.allocation = check_mode(allocation)
        self.allocator = Allocator(self.allocation_inverse, self.thrust_max, self.allocation)

    def compute(self, state: np.ndarray, pose_d: np.ndarray, rate_d: np.ndarray,
                acceleration_d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Motor forces (N) and the inner loop's error nu - nu_r for one instant."""
        errors = body_frame_errors(state, pose_d, rate_d, acceleration_d)
        g = self.gains
        correction, correction_dot = -g.k_pose * errors.pose, -g.k_pose * errors.pose_dot
        linear, linear_dot = limited(correction[:3], correction_dot[:3], g.speed_limit)
        angular, angular_dot = correction[3:], correction_dot[3:]
        if g.rate_limit > 0.0:
            held = np.abs(angular) > g.rate_limit
            angular, angular_dot = np.clip(angular, -g.rate_limit, g.rate_limit), np.where(held, 0.0, angular_dot)
        correction = np.concatenate((linear, angular))
        correction_dot = np.concatenate((linear_dot, angular_dot))
        inner_error = errors.velocity - correction                               # nu - nu_r
        acceleration = errors.nu_d_dot + correction_dot - g.k_velocity * inner_error
        nu = np.asarray(state[:6], float)
        tau = self.mass * acceleration + self.drag * np.abs(nu) * nu             # M^ a + D^(nu) nu
        return self.allocator(tau), inner_error

    def outputs(self, inputs: list[float]) -> list[float]:
        """[f, s] of :meth:`compute` from the controller contract's 30 inputs."""
        forces, s = self.compute(*contract_inputs(np.array(inputs, dtype=float)))
        return forces.tolist() + s.tolist()
