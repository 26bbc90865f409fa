"""Slotine's sliding-mode controller for Subjugator, eqs 17-33.

The paper's equations are partly garbled in print; docs/equations.md maps
each to what is computed here.  In short, with the pose error in the world
frame e = eta - eta_d and J = diag(R123, T) of eq 3:

* pose error in the body frame    x_b = J^-1(eta) e                (eq 19's "rotated" x)
* velocity error                  q~  = nu - J^-1(eta) eta_d_dot   (eq 19's q~)
* sliding surface                 s   = q~ + lim(Lambda x_b)     (eq 19; lim limits the
                                        speed asked for far from the path, lim(v) = v near it)
* reference velocity              q_r = nu - s, and its rate a_r
* equivalent control              tau^ = M^ a_r + C^(nu) nu         (eq 20)
* switching gain                  K   = F + eta, F >= |M~ a_r + C~ nu|  (eq 31)
* control                         tau = tau^ - K sat(s / phi)       (eqs 21-22)
* motor forces                    f   = B^-1 tau within 107 N       (eq 14; allocation.py
                                        says how a demand beyond the motors is cut)

With the nominal model M^, C^ and the true one M = M^ + M~, the Lyapunov
function V = s' M s / 2 (eq 23) then decreases as in eq 33 while the motors
can deliver tau; docs/equations.md ("Saturation") says what remains when they
cannot.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..common.compiled import compiled_or_source
from ..common.kinematics import singular_pitch
from ..common.vehicle import VehicleDynamics, VehicleParameters
from . import sliding_law_kernel as _sliding_law_kernel_source
from .allocation import DEFAULT_MODE, check_mode

#: Eqs 19-22 and 31, written in the kernel sliding_law_kernel.py (compiled where the build could).
sliding_law_kernel = compiled_or_source(_sliding_law_kernel_source)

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
#: Largest speed (m/s) and rate (rad/s) the sliding surface asks for on the way to
#: the path (lim in eq 19, sliding_law_kernel.speed_limit); 0 is no limit (the
#: printed eq 19).
APPROACH_SPEED = 0.0
APPROACH_RATE = 0.0


def saturation(a: np.ndarray) -> np.ndarray:
    """sat of eq 22: a inside the unit interval, sgn(a) outside."""
    return np.clip(a, -1.0, 1.0)


def switching(s: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """sat(s / phi) of eq 21, with phi = 0 meaning the sign function."""
    return np.array([sliding_law_kernel.layer_switch(a, b)
                     for a, b in zip(np.asarray(s, float).tolist(), np.asarray(phi, float).tolist())])


@dataclass(frozen=True)
class BodyFrameErrors:
    """The tracking errors of one instant in the body frame (eq 19's x_b and q~)."""

    pose: np.ndarray        # x_b = J^-1(eta) (eta - eta_d), m and rad
    pose_dot: np.ndarray    # d x_b / dt, m/s and rad/s
    velocity: np.ndarray    # q~ = nu - nu_d, m/s and rad/s
    nu_d_dot: np.ndarray    # d nu_d / dt, m/s^2 and rad/s^2


def body_frame_errors(state: np.ndarray, pose_d: np.ndarray, rate_d: np.ndarray,
                      acceleration_d: np.ndarray) -> BodyFrameErrors:
    """Pose error rotated into the body frame by J^-1 of eq 3, its exact rate
    from the fed-back velocities, the velocity error and the desired body
    acceleration (sliding_law_kernel.body_frame_errors).  Shared by every controller
    law (sliding mode here, PD in pd_law.py)."""
    try:
        return BodyFrameErrors(*sliding_law_kernel.body_frame_errors(
            *(np.ascontiguousarray(v, float) for v in (state, pose_d, rate_d, acceleration_d))))
    except ArithmeticError as error:
        raise singular_pitch(error) from None


@dataclass(frozen=True)
class SlidingModeGains:
    lam: np.ndarray          # 1/s
    eta: np.ndarray          # N, N.m
    phi: np.ndarray          # m/s, rad/s
    uncertainty_bound: float  # 1
    approach_speed: float = APPROACH_SPEED   # m/s, 0 = no limit
    approach_rate: float = APPROACH_RATE     # rad/s, 0 = no limit


class SlidingModeController:
    """The control law, free of FMI, so that hil-serve and tests can run it directly."""

    def __init__(self, nominal: VehicleParameters, gains: SlidingModeGains,
                 allocation: int = DEFAULT_MODE) -> None:
        self.model = VehicleDynamics(nominal)
        self.gains = gains
        self.thrust_max = float(nominal.thrust_max)
        self.allocation = check_mode(allocation)
        self._gains = tuple(np.array(v, dtype=float) for v in (gains.lam, gains.eta, gains.phi))
        self._model = (self.model.mass_diagonal, self.model.added_mass, self.model.drag,
                       float(gains.uncertainty_bound), self.model.allocation_inverse)
        self._approach = (float(gains.approach_speed), float(gains.approach_rate))

    def compute(self, state: np.ndarray, pose_d: np.ndarray, rate_d: np.ndarray,
                acceleration_d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Motor forces (N) and the sliding variable s for one instant (eqs 19-22, 31, 14)."""
        try:
            return sliding_law_kernel.sliding_mode(
                *(np.ascontiguousarray(v, float) for v in (state, pose_d, rate_d, acceleration_d)),
                *self._gains, *self._model, self.thrust_max, self.allocation, *self._approach)
        except ArithmeticError as error:
            raise singular_pitch(error) from None
