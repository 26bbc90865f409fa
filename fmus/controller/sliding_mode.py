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
from .allocation import DEFAULT_MODE, QP, SCALE, Allocator, check_mode
from .integral_action import DISTURBANCE_BOUND, INTEGRAL_RATE, DisturbanceEstimate
from .qp_allocation import FAULT_PRIORITY_WEIGHTS, PRIORITY_WEIGHTS

#: Eqs 19-22 and 31, written in the kernel sliding_law_kernel.py (compiled where the build could).
sliding_law_kernel = compiled_or_source(_sliding_law_kernel_source)

#: Default gains, chosen once here (results/robustness/README.md, "SMC tuning under
#: saturation", has the sweeps: results/robustness/smc_tuning_saturation/, made by
#: `subjugator study smc-tuning-pairs`).  Motors clipped one by one would throw the
#: yaw moment away (the heading then stays 50-80 deg off for 7 s); with the direction
#: kept (allocation.py) the approach is what the surface asks for.  The gains are
#: chosen on the paper's scenario with truth feedback on the Jacobi master, where ITAE
#: is the approach alone and no sensor noise decides the ranking: the lowest ITAE with
#: the heading within 10 deg by 3.7 s (0.3 s of margin on a 4 s target) and no motor
#: reversal, with the ``pairs`` allocation (allocation.py).  The heading trades against ITAE: once the vehicle faces the
#: path's heading (east), the 6 m to the north are flown sideways on the sway pair
#: (0.67 m/s top speed against 1.02 m/s ahead), so a later turn is a faster approach.
#: The chosen point: ITAE 56.9 m s^2, heading within 10 deg at 3.69 s (truth
#: feedback, Jacobi); with the EKF in the loop 547.9 m s^2 and 3.70 s.
#:
#: * eta 180 N: 84 % of a motor pair's 214 N, so the approach starts at full thrust
#:   (150 N: 58.5 m s^2, heading at 3.55 s); eta 50 N.m: 63 % of the surge pair's yaw
#:   moment (2 x 107 N x 0.37 m = 79 N.m), so that the turn is fast (35 N.m: 48.7
#:   m s^2 but the heading within 10 deg only at 4.96 s);
#: * lambda 3 and 4 1/s: on the surface the pose error decays as exp(-lambda t);
#:   the heading's 4 1/s takes it from 90 to 10 deg in 0.55 s, which lets the turn
#:   start late (lambda_r 3: 61.8 m s^2, heading at 3.22 s).  The approach speed is limited to 4 m/s
#:   (APPROACH_SPEED below), so that far from the path the surface asks for a speed
#:   towards it, not the pose error times lambda (21.6 m/s at 7.2 m);
#: * phi 0.2 m/s and 0.2 rad/s: inside the layer the law is a linear feedback of
#:   gain K / phi (900 N s/m and 250 N.m s/rad at least), and the estimate's noise
#:   reaches the motors through it: phi 0.05 m/s gave 2.5 times the thrust
#:   variation with the EKF in the loop for 1 % less ITAE (smc_tuning_saturation/).
#:   The sampled layer stays below its stability limit: h eta / (M phi) at 10 ms is
#:   0.11 in surge and 0.49 in pitch, the lightest axis (5.1 kg m^2).
#:   The price: inside the layer the tracking error is bounded by phi / lambda
#:   (Slotine and Li 1991, section 7.2), 6.7 cm against 1 cm, which shows only
#:   where the model is wrong (results/robustness/README.md); and with the EKF the
#:   thrust varies 56 N/s after settling (40 N/s with ``scale``'s gains): the larger
#:   eta_r and lambda_r pass more of the heading estimate's noise to the surge pair.
#:
#: Lambda, 1/s: bandwidth of the sliding surface, pose error decays as exp(-lambda t).
LAMBDA = (3.0, 3.0, 3.0, 4.0, 4.0, 4.0)
#: eta of eq 31, N (u v w) and N.m (p q r): the guaranteed rate of reaching s = 0.
ETA = (180.0, 180.0, 180.0, 50.0, 50.0, 50.0)
#: Boundary-layer thickness phi of eq 21, m/s (u v w) and rad/s (p q r); 0 is sgn.
PHI = (0.2, 0.2, 0.2, 0.2, 0.2, 0.2)
#: Bound on |true/nominal - 1| of the hydrodynamic terms that K must cover
#: (eq 31).  1 covers true hydrodynamics from 0 to 2 times nominal: the paper's
#: "under or over estimation of the dynamics by as much as half" (V), the range
#: 0.5-2.  (3 covers 0-4, the range of Figures 8-9; the robustness study runs both,
#: results/robustness/README.md.)
UNCERTAINTY_BOUND = 1.0
#: Largest speed (m/s) and rate (rad/s) the sliding surface asks for on the way to
#: the path (lim in eq 19, sliding_law_kernel.speed_limit); 0 is no limit (the
#: printed eq 19).  4 m/s is four times the vehicle's top speed (surge, 1.02 m/s
#: against the drag of 206 kg/m with 214 N): it changes nothing at the speeds the
#: vehicle can fly (lim(v) = v within 3 % below 1 m/s) and keeps far from the path
#: the direction of the demand towards it (2 m/s: 59.3 against 56.9 m s^2, the
#: surface then cuts speeds the motors could still give).  The rate is not limited:
#: the heading error is at most pi.
APPROACH_SPEED = 4.0
APPROACH_RATE = 0.0


def saturation(a: np.ndarray) -> np.ndarray:
    """sat of eq 22: a inside the unit interval, sgn(a) outside."""
    return np.clip(a, -1.0, 1.0)


def switching(s: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """sat(s / phi) of eq 21, with phi = 0 meaning the sign function."""
    return np.array([sliding_law_kernel.layer_switch(a, b)
                     for a, b in zip(np.asarray(s, float).tolist(), np.asarray(phi, float).tolist())])


def contract_inputs(inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(state, pose_d, rate_d, acceleration_d), as views, of a controller's 30 inputs in the
    contract's order [pose_d, rate_d, acceleration_d, state] (docs/interfaces.md; the
    positions are the kernel's, sliding_law_kernel.POSE_D etc.)."""
    k = _sliding_law_kernel_source
    return (inputs[k.STATE:k.STATE + 12], inputs[k.POSE_D:k.POSE_D + 6], inputs[k.RATE_D:k.RATE_D + 6],
            inputs[k.ACCELERATION_D:k.ACCELERATION_D + 6])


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
    integral_rate: tuple = INTEGRAL_RATE     # omega_I, 1/s; 0 = no integral action (integral_action.py)
    disturbance_bound: tuple = DISTURBANCE_BOUND  # D, N and N.m: the clamp of the estimate d^
    qp_weights: tuple = PRIORITY_WEIGHTS     # the QP allocation's w_i (qp_allocation.py)
    qp_fault_weights: tuple = FAULT_PRIORITY_WEIGHTS   # its w_i once a motor is declared failed


class SlidingModeController:
    """The control law, free of FMI, so that hil-serve and tests can run it directly."""

    def __init__(self, nominal: VehicleParameters, gains: SlidingModeGains,
                 allocation: int = DEFAULT_MODE) -> None:
        self.model = VehicleDynamics(nominal)
        self.gains = gains
        self.thrust_max = float(nominal.thrust_max)
        self.allocation = check_mode(allocation)
        self.allocator = Allocator(self.model.allocation_inverse, self.thrust_max, self.allocation,
                                   gains.qp_weights, gains.qp_fault_weights)
        self.disturbance = DisturbanceEstimate(gains.integral_rate, gains.eta, gains.phi,
                                               gains.disturbance_bound)
        self._surface = np.zeros(6)
        #: With the QP or the integral action the kernel returns the unsaturated B^-1 tau
        #: (mode scale with no limit), and the allocation runs here on B f - d^; otherwise
        #: the kernel allocates.
        self._allocate_here = self.allocation == QP or self.disturbance.active
        kernel_limit, kernel_mode = ((float("inf"), SCALE) if self._allocate_here
                                     else (self.thrust_max, self.allocation))
        #: The law's arguments after the inputs, in the kernel's order (sliding_mode's and
        #: sliding_mode_outputs').
        self._constants = (*(np.array(v, dtype=float) for v in (gains.lam, gains.eta, gains.phi)),
                           self.model.mass_diagonal, self.model.added_mass, self.model.drag,
                           float(gains.uncertainty_bound), self.model.allocation_inverse,
                           kernel_limit, kernel_mode,
                           float(gains.approach_speed), float(gains.approach_rate))

    def compute(self, state: np.ndarray, pose_d: np.ndarray, rate_d: np.ndarray,
                acceleration_d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Motor forces (N) and the sliding variable s for one instant (eqs 19-22, 31, 14)."""
        return self._law(*(np.ascontiguousarray(v, float) for v in (state, pose_d, rate_d, acceleration_d)))

    def outputs(self, inputs: list[float]) -> list[float]:
        """[f, s] of :meth:`compute` from the controller contract's 30 inputs, the list of
        floats the FMU holds (the kernel takes it as it is and returns a list: one call, no
        array made here).  A non-finite input raises ValueError."""
        outputs = self._kernel(sliding_law_kernel.sliding_mode_outputs, inputs)
        if self._allocate_here:
            outputs[:6] = self._allocated(np.array(outputs[:6])).tolist()
            self._surface = np.array(outputs[6:])
        return outputs

    def advance(self, step_size: float) -> None:
        """Integrate the disturbance estimate over one step with the last s (a no-op
        without integral action)."""
        if self.disturbance.active:
            self.disturbance.advance(self._surface, step_size)

    def _allocated(self, unsaturated: np.ndarray) -> np.ndarray:
        """Motor forces for the kernel's unsaturated B^-1 tau, less the disturbance estimate."""
        return self.allocator(self.allocator.allocation_matrix @ unsaturated - self.disturbance.estimate)

    def _law(self, state: np.ndarray, pose_d: np.ndarray, rate_d: np.ndarray,
             acceleration_d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The kernel's sliding_mode on contiguous float arrays."""
        forces, s = self._kernel(sliding_law_kernel.sliding_mode, state, pose_d, rate_d, acceleration_d)
        if self._allocate_here:
            forces = self._allocated(forces)
            self._surface = np.array(s)
        return forces, s

    def _kernel(self, function, *inputs):
        """``function`` of the kernel on ``inputs`` and the law's constants; the pitch
        singularity as the project's error."""
        try:
            return function(*inputs, *self._constants)
        except ArithmeticError as error:
            raise singular_pitch(error) from None
