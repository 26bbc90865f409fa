"""Continuous extended Kalman filter of eqs 34-39, integrated stably.

Model (eq 34): x_dot = a(x, u) + G w, with a the nominal vehicle of eqs 3
and 9 and w white acceleration noise of spectral density Q.  Measurement
(eq 35): z = H x + v, H the selection of eq 39, v of spectral density R.
Filter (eqs 36-38):

    x^_dot = a(x^, u) + K (z - H x^),   P_dot = A P + P A' + G Q G' - P H' R^-1 H P,
    K = P H' R^-1.

Why not an explicit Runge-Kutta step on all of it: with precise sensors
R^-1 is large, the term -P H' R^-1 H P makes the Riccati equation stiff,
and an explicit Euler step of 10 ms diverges.  Each step of size h is
therefore split (Lie-Trotter) into the two flows whose sum is eqs 36-37:

1. prediction, x^_dot = a(x^, u) and P_dot = A P + P A' + G Q G' with A
   held at x^(t).  The state, nonlinear and not stiff (|eig A| is a few per
   second), takes a classical RK4 step.  The covariance equation is linear
   with constant coefficients, so its flow is computed exactly (to
   round-off): P(h) = e^{A h} P e^{A' h} + int_0^h e^{A s} G Q G' e^{A' s} ds
   (Van Loan, IEEE TAC 23(3), 1978), summed as the Taylor series of that
   flow (see :func:`lyapunov_flow`).  An exact flow keeps P symmetric
   positive definite at any h, which RK4 does not once |eig A| h > 2.8;
2. measurement, x^_dot = P H' R^-1 (z - H x^) and P_dot = -P H' R^-1 H P with
   z held over the step: solved exactly.  In information form the flow is
   Y_dot = H' R^-1 H, (Y x^)_dot = H' R^-1 z, so after h
       P+ = P - P H' (H P H' + R/h)^-1 H P,   x^+ = x^ + P H' (H P H' + R/h)^-1 (z - H x^),
   evaluated in Joseph form.  This is unconditionally stable and keeps P
   symmetric positive definite for any h and any R.

A sensor sampled every h seconds with variance sigma^2 has the spectral
density R = sigma^2 h, so R/h is simply the sensor variance.
"""
from __future__ import annotations

import math

import numpy as np

from ..common.kinematics import euler_rate_map, pose_rate_jacobian, rotation_body_to_ned, wrap_angle
from ..common.measurement import ANGLE_MEASUREMENTS, MEASURED_INDEX, selection_matrix
from ..common.vehicle import VehicleDynamics, VehicleParameters, rk4_step

YAW_AND_ROLL = (9, 11)
VELOCITIES = np.arange(6)
#: Largest ||L||_1 tau of one sub-step of :func:`lyapunov_flow`: the series
#: then converges at least like 2^-k / k!, without cancellation.
SERIES_RADIUS = 0.5
ROUND_OFF = np.finfo(float).eps


def lyapunov_flow(a: np.ndarray, p: np.ndarray, q: np.ndarray, h: float) -> np.ndarray:
    """P(h) for P_dot = L(P) + Q, L(X) = A X + X A', with A and Q constant (eq 37 without
    its measurement term), exact up to round-off.

    The equation is linear with constant coefficients, so P(t) is analytic
    and its Taylor series converges for every t:
        P(tau) = sum_k T_k,  T_0 = P,  T_1 = tau (L(P) + Q),  T_{k+1} = tau / (k+1) L(T_k),
    which is e^{A tau} P e^{A' tau} plus Van Loan's discrete process noise
    int_0^tau e^{A s} Q e^{A' s} ds; RK4 is this series cut after T_4.
    With ||L||_1 <= 2 ||A||_1, the step h is split into n sub-steps with
    theta = ||L||_1 tau <= 1/2, and the series is cut after the last T_k whose
    successor's bound, ||T_{k+1}|| <= theta^(k+1) / (k+1)! ||P + tau Q||, is
    below round-off.  The terms are symmetric (L maps symmetric matrices to
    symmetric ones), so L(T) = A T + (A T)' costs one product.
    """
    norm = 2.0 * float(np.abs(a).sum(axis=0).max())
    if not math.isfinite(norm):
        raise FloatingPointError("the Jacobian A of eq 39 is not finite: the estimate has diverged")
    substeps = max(1, math.ceil(norm * h / SERIES_RADIUS))
    tau = h / substeps
    theta = norm * tau
    terms, next_bound = 1, theta ** 2 / 2.0        # ||T_{k+1}|| / ||P|| <= theta^(k+1) / (k+1)!
    while next_bound > ROUND_OFF:
        terms += 1
        next_bound *= theta / (terms + 1)
    product = np.empty_like(p)
    for _ in range(substeps):
        np.matmul(a, p, out=product)
        term = tau * (product + product.T + q)             # T_1
        total = p + term
        for k in range(2, terms + 1):
            # T_k = tau / k L(T_{k-1}), in place: numpy's allocations cost more than
            # the arithmetic of a 12x12 product.
            np.matmul(a, term, out=product)
            np.add(product, product.T, out=term)
            term *= tau / k
            total += term
        p = total
    return p


class ContinuousEKF:
    """State x^ = [u v w p q r x y z phi theta psi] and covariance P."""

    def __init__(self, nominal: VehicleParameters, process_noise: np.ndarray,
                 measurement_variance: np.ndarray, state: np.ndarray,
                 covariance: np.ndarray) -> None:
        self.model = VehicleDynamics(nominal)
        self.h = selection_matrix()
        self.process = np.zeros((12, 12))
        self.process[:6, :6] = np.diag(process_noise)        # G Q G' with G = [I; 0]
        self.measurement_variance = np.diag(measurement_variance)
        self._variance_diagonal = np.asarray(measurement_variance, dtype=float).copy()
        # H of eq 39 selects states, so H x = x[MEASURED_INDEX], P H' = P[:, MEASURED_INDEX]
        # and H P H' = P[MEASURED_INDEX][:, MEASURED_INDEX]: no product with H is needed.
        self._measured = MEASURED_INDEX
        self._measured_block = np.ix_(MEASURED_INDEX, MEASURED_INDEX)
        self.state = np.asarray(state, dtype=float).copy()
        self.covariance = np.asarray(covariance, dtype=float).copy()
        self.identity = np.eye(12)

    def jacobian(self, state: np.ndarray) -> np.ndarray:
        """A of eq 39 for the nominal model."""
        a = np.zeros((12, 12))
        a[VELOCITIES, VELOCITIES] = self.model.drag_jacobian_diagonal(state[:6])
        a[6:9, 0:3] = rotation_body_to_ned(state[9], state[10], state[11])
        a[9:12, 3:6] = euler_rate_map(state[9], state[10])
        a[6:, 6:] = pose_rate_jacobian(state[6:], state[:6])
        return a

    def predict(self, tau: np.ndarray, step: float) -> None:
        """Flow 1: eq 36 and eq 37 without their measurement terms; RK4 for the
        state, the exact flow of the linear covariance equation for P."""
        a = self.jacobian(self.state)
        self.state = rk4_step(lambda x: self.model.derivative(x, tau), self.state, step)
        p = lyapunov_flow(a, self.covariance, self.process, step)
        self.covariance = 0.5 * (p + p.T)

    def correct(self, measurement: np.ndarray) -> None:
        """Flow 2: the measurement terms of eqs 36-38, solved exactly over the step.
        H (eq 39) is a selection, so H x^, H P H' and P H' are picked out of x^
        and P by index rather than multiplied."""
        measured, p = self._measured, self.covariance
        residual = measurement - self.state[measured]                        # z - H x^
        for i in ANGLE_MEASUREMENTS:                  # scalar wrap: same bits, no array overhead
            residual[i] = wrap_angle(float(residual[i]))
        p_ht = p[:, measured]                                                # P H'
        innovation = p[self._measured_block] + self.measurement_variance     # H P H' + R/h
        gain = np.linalg.solve(innovation, p_ht.T).T                         # P H' (H P H' + R/h)^-1
        self.state = self.state + gain @ residual
        for i in YAW_AND_ROLL:
            self.state[i] = wrap_angle(float(self.state[i]))
        joseph = self.identity - gain @ self.h                               # I - K H
        p = joseph @ p @ joseph.T + (gain * self._variance_diagonal) @ gain.T   # Joseph form, R diagonal
        self.covariance = 0.5 * (p + p.T)

    def step(self, tau: np.ndarray, measurement: np.ndarray, step: float) -> None:
        self.predict(tau, step)
        self.correct(measurement)
