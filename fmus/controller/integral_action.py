"""Integral action for the sliding-mode law, and eta derived from stated bounds (eq 31).

Why: inside the boundary layer the law of eq 21 is a linear feedback of gain K / phi on
s (sliding_mode.py), so a constant disturbance d the model does not hold (a buoyancy
offset, the drag of a steady current on a vehicle holding station) is balanced by a
constant s = phi d / K, and on the surface s = q~ + Lambda x_b that is a pose error
x_b = phi d / (K lambda) (Slotine and Li 1991, Applied Nonlinear Control, section 7.2).
The disturbance estimate here removes it:

    d^(t) = k_I integral_0^t s dt,    k_I = (K_0 / phi) omega_I,    |d^_i| <= D_i
    tau   = tau_smc - d^        (tau_smc of eqs 20-22, before the allocation)

d^ is an integral disturbance observer on the sliding variable: with d constant the
loop is at rest only where s = 0, so x_b = 0 and d^ = d.  Per DOF, inside the layer,
M s_dot = -(K_0/phi) s - k_I integral s + d (d > 0 pushes s up, so s > 0 while d^ < d): a PI on s whose integral pole is at about
-omega_I while omega_I << K_0 / (phi M) (the layer's own pole, 8 1/s and more for
Subjugator's heave), so omega_I (the FMU parameters integral_rate_<dof>, 1/s) is the
rate at which the offset is removed.  K_0 = eta is the gain at rest (F = 0 there).
d^ is clamped to the disturbance bound D_i, so that a saturated approach winds the
integral up to at most the disturbance the design allows for (anti-windup by clamping;
Astrom and Hagglund 2006, Advanced PID Control, section 3.5).

eta from the bounds (eqs 29-33): eq 31 asks K = F + eta with F at least the size of
everything eq 29 leaves, i.e. the model error (the kernel's
uncertainty_bound (|M_a^ a_r| + |C^ nu|)) and the disturbance D_i the model does not
hold; eta_i itself is what makes s reach 0: with s' M s_dot <= -sum eta_i |s_i| (eq 33),
each |s_i| falls at least at eta_i / M_i, so from |s_i(0)| <= S_i the surface is
reached within t_r if eta_i >= M_i S_i / t_r (Slotine and Li 1991, eq 7.6).  So

    eta_i = D_i + M_i S_i / t_r                                  (eta_from_bounds)

with M_i the nominal rigid-body plus added mass or inertia (eq 10), D_i the FMU
parameters disturbance_bound_<dof>, S_i reaching_surface_<dof> and t_r reaching_time.
docs/integral_smc.md has the derivation and the values.
"""
from __future__ import annotations

import numpy as np

#: Defaults of the bounds (the FMU parameters' starts).  D: 20 N covers a 1.5 % buoyancy
#: offset of Subjugator's 667 N weight (10 N) twice over, and the drag of a 0.3 m/s current
#: on the surge axis (206 kg/m x 0.09 = 19 N); 5 N.m the moment of 20 N at a quarter of
#: the hull's length.  S: 1 m/s and 1 rad/s, the surface a 0.3 m step asks for at lambda 3 1/s;
#: t_r: 1 s.
DISTURBANCE_BOUND = (20.0, 20.0, 20.0, 5.0, 5.0, 5.0)
REACHING_SURFACE = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
REACHING_TIME = 1.0
#: The default integral rate omega_I (1/s) of every DOF: 0, no integral action (the paper's law).
INTEGRAL_RATE = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def eta_from_bounds(mass: np.ndarray, disturbance_bound: np.ndarray, reaching_surface: np.ndarray,
                    reaching_time: float) -> np.ndarray:
    """eta_i = D_i + M_i S_i / t_r (module docstring; eqs 31-33, Slotine and Li eq 7.6), N and N.m."""
    if not reaching_time > 0.0:
        raise ValueError(f"reaching_time = {reaching_time!r}: expected a time > 0 s")
    return (np.asarray(disturbance_bound, float)
            + np.asarray(mass, float) * np.asarray(reaching_surface, float) / float(reaching_time))


class DisturbanceEstimate:
    """d^ = k_I integral s dt, per DOF, clamped to +-D (module docstring)."""

    def __init__(self, integral_rate: np.ndarray, eta: np.ndarray, phi: np.ndarray,
                 disturbance_bound: np.ndarray) -> None:
        rate = np.asarray(integral_rate, float)
        phi = np.asarray(phi, float)
        # In the layer the feedback gain is K_0 / phi; with phi = 0 (the sign function) no
        # linear gain exists, and eta (N per m/s, one per unit of s) stands in for it.
        layer_gain = np.asarray(eta, float) / np.where(phi > 0.0, phi, 1.0)
        self.gain = layer_gain * rate                   # k_I, N/m and N.m/rad
        self.bound = np.asarray(disturbance_bound, float)
        self.active = bool(np.any(rate > 0.0))
        self.estimate = np.zeros(rate.shape)             # d^, N and N.m

    def advance(self, surface: np.ndarray, step_size: float) -> None:
        """d^ after one step of ``step_size`` s with s held (explicit Euler), clamped."""
        self.estimate = np.clip(self.estimate + self.gain * np.asarray(surface, float) * step_size,
                                -self.bound, self.bound)
