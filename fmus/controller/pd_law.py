"""The PD baseline of eq 16, one loop per body axis: the law and its gains, free of FMI.

Subjugator flew a series of hand-tuned PD loops before the sliding-mode
controller (paper, III.A).  This is that baseline; its FMU, a drop-in for
the SMC's, is fmus/controller/pd_fmu.py.

Eq 16, u = k_p e + k_d e_dot, per body axis, on the same body-frame errors
as the SMC (sliding_mode.body_frame_errors):

* x_b = J^-1(eta) (eta - eta_d), the pose error rotated into the body frame,
  and x_b_dot its exact rate from the fed-back velocities (no numerical
  differentiation of noisy signals); eq 16's e is -x_b (desired minus actual);
* tau = -(K_p x_b + K_d x_b_dot), component by component;
* f = B^-1 tau within 107 N (eq 14, paper IV.B), cut as allocation.py says when
  the demand is beyond the motors (the SMC's allocation, the same code).

The law also returns the PD's error combination s = x_b_dot + (K_p / K_d) x_b,
so that tau = -K_d s: the PD's counterpart of the sliding variable of eq 19
(a surface of slope K_p / K_d, 1/s), in the same units (m/s, rad/s).  No model
enters the law: there is no equivalent control and no feed-forward, which is
what the robustness study (Figures 8-9) compares against.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..common.vehicle import NOMINAL, THRUST_MAX, allocation_matrix
from .allocation import DEFAULT_MODE, Allocator, check_mode
from .sliding_mode import body_frame_errors, contract_inputs

#: The PD gains, chosen once here.  Eq 16 gives none; the paper's were found by
#: trial and error (III.A).  Here the three linear loops share one K_p and one
#: K_d, tuned once at hydro_scale 1 for the lowest position ITAE on the default
#: scenario (EKF in the loop, 300 s), over two grids run with the tool itself
#: (tables in results/robustness/pd_tuning*/, described in results/robustness/README.md):
#:   subjugator sweep --grid controller=pd
#:     --grid controller.kp_u+controller.kp_v+controller.kp_w=50,100,200,400
#:     --grid controller.kd_u+controller.kd_v+controller.kd_w=50,100,200,400
#:     --set controller.kp_p=20 ... --set controller.kd_r=20 --out results/robustness/pd_tuning
#: and the same with K_p = 800,1600,3200 and K_d = 100,200,400 (pd_tuning_high_gain).
#: ITAE falls with K_p over the whole range (26164 m s^2 at 50 N/m, 3155 at 400,
#: 609 at 3200) and hardly depends on K_d; the best of the grids, K_p = 3200 N/m
#: and K_d = 400 N.s/m, is taken (ITAE 608.6 m s^2, thrust total variation 20 N/s).
#: That tuning clipped each motor on its own; the gains were kept when both
#: controllers moved to the direction-keeping allocation (allocation.py): with the
#: default ``pairs`` ITAE 606 with the EKF and 459 with truth feedback on the
#: Jacobi master (``scale``: 610 and 467; clipped: 609 and 458), the heading still
#: 10 deg off until 9.4 s (the yaw loop is weak).
#: The angular loops were not tuned: K_p = 20 N.m/rad and K_d = 20 N.m.s/rad give,
#: with the nominal inertias (5.1, 32.2, 30.5 kg m^2), natural frequencies of
#: 2.0, 0.8, 0.8 rad/s and damping ratios 0.99, 0.39, 0.40 (roll, pitch, yaw).
#: K_p: N/m (u v w), N.m/rad (p q r).
KP = (3200.0, 3200.0, 3200.0, 20.0, 20.0, 20.0)
#: K_d: N.s/m (u v w), N.m.s/rad (p q r).
KD = (400.0, 400.0, 400.0, 20.0, 20.0, 20.0)


@dataclass(frozen=True)
class PDGains:
    """K_p and K_d of eq 16, one per body axis (the defaults are KP and KD above)."""

    kp: np.ndarray   # N/m, N.m/rad
    kd: np.ndarray   # N.s/m, N.m.s/rad (> 0)


class PDController:
    """Eq 16 per body axis, free of FMI so that tests can run it directly."""

    def __init__(self, gains: PDGains, length: float = NOMINAL.length,
                 width: float = NOMINAL.width, thrust_max: float = THRUST_MAX,
                 allocation: int = DEFAULT_MODE) -> None:
        self.gains = gains
        # B depends on the geometry only (eq 14), so take it from the nominal model.
        geometry = replace(NOMINAL, length=length, width=width)
        self.allocation_inverse = np.linalg.inv(allocation_matrix(geometry))
        self.thrust_max = thrust_max
        self.allocation = check_mode(allocation)
        self.allocator = Allocator(self.allocation_inverse, self.thrust_max, self.allocation)

    def compute(self, state: np.ndarray, pose_d: np.ndarray, rate_d: np.ndarray,
                acceleration_d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Motor forces (N) and the PD's error combination s for one instant."""
        errors = body_frame_errors(state, pose_d, rate_d, acceleration_d)
        kp, kd = self.gains.kp, self.gains.kd
        tau = -(kp * errors.pose + kd * errors.pose_dot)                     # eq 16
        s = errors.pose_dot + (kp / kd) * errors.pose                        # tau = -K_d s
        forces = self.allocator(tau)  # eq 14
        return forces, s

    def outputs(self, inputs: list[float]) -> list[float]:
        """[f, s] of :meth:`compute` from the controller contract's 30 inputs [pose_d, rate_d,
        acceleration_d, state], a list of floats."""
        forces, s = self.compute(*contract_inputs(np.array(inputs, dtype=float)))
        return forces.tolist() + s.tolist()

