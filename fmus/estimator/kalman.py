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
   flow (see kalman_flow_kernel_prediction.lyapunov_flow_into).  An exact flow keeps P symmetric
   positive definite at any h, which RK4 does not once |eig A| h > 2.8;
2. measurement, x^_dot = P H' R^-1 (z - H x^) and P_dot = -P H' R^-1 H P with
   z held over the step: solved exactly.  In information form the flow is
   Y_dot = H' R^-1 H, (Y x^)_dot = H' R^-1 z, so after h
       P+ = P - P H' (H P H' + R/h)^-1 H P,   x^+ = x^ + P H' (H P H' + R/h)^-1 (z - H x^),
   evaluated in Joseph form.  This is unconditionally stable and keeps P
   symmetric positive definite for any h and any R.

A sensor sampled every h seconds with variance sigma^2 has the spectral
density R = sigma^2 h, so R/h is simply the sensor variance.

The two flows are written in the kernel fmus/estimator/kalman_flow_kernel.py and its
parts (compiled by Pythran where the build could); this module holds the
filter's state and its constants.
"""
from __future__ import annotations

import numpy as np

from ..common.compiled import compiled_or_source, substitute_helpers
from ..common.kinematics import rigid_body_kernel, singular_pitch
from ..common.measurement import ANGLE_MEASUREMENTS, MEASURED_INDEX, selection_matrix
from ..common.vehicle import VehicleDynamics, VehicleParameters
from . import kalman_flow_kernel as _kalman_flow_kernel_source


def _first_term_into(product, q, tau, flowed, term, total) -> None:
    np.multiply(tau, product + product.T + q, out=term)
    np.add(flowed, term, out=total)


def _next_term_into(product, scale, term, total) -> None:
    np.multiply(scale, product + product.T, out=term)
    total += term


#: Interpreted, numpy does in one call each what the kernel's written-out loops
#: (there for the BLAS-free compiled twin) do in hundreds of interpreted steps:
#: the same mathematics, substituted helper by helper in the kernel and its parts
#: (compiled.substitute_helpers).  A's "nonzero rows" are then A itself, which
#: numpy's dense product takes.
NUMPY_HELPERS = {
    "solve_spd": np.linalg.solve,
    "product_into": lambda a, b, out: np.matmul(a, b, out=out),
    "nonzero_rows": lambda a: a,
    "sparse_product_into": lambda rows, b, out: np.matmul(rows, b, out=out),
    "first_term_into": _first_term_into,
    "next_term_into": _next_term_into,
    "symmetric_part_into": lambda p, out: np.multiply(0.5, p + p.T, out=out),
    "transpose_into": lambda a, out: np.copyto(out, a.T),
    "identity_into": lambda out: np.copyto(out, np.eye(out.shape[0])),
}

kalman_flow_kernel = compiled_or_source(_kalman_flow_kernel_source)
if kalman_flow_kernel is _kalman_flow_kernel_source:
    substitute_helpers(_kalman_flow_kernel_source, NUMPY_HELPERS)

#: P(h) of the prediction's covariance equation (eq 37 without its measurement term).
lyapunov_flow = kalman_flow_kernel.lyapunov_flow


class ContinuousEKF:
    """State x^ = [u v w p q r x y z phi theta psi] and covariance P."""

    def __init__(self, nominal: VehicleParameters, process_noise: np.ndarray,
                 measurement_variance: np.ndarray, state: np.ndarray,
                 covariance: np.ndarray) -> None:
        self.model = VehicleDynamics(nominal)
        self.thrust_max = float(nominal.thrust_max)
        self.h = selection_matrix()
        self.process = np.zeros((12, 12))
        self.process[:6, :6] = np.diag(process_noise)        # G Q G' with G = [I; 0]
        self.variance = np.asarray(measurement_variance, dtype=float).copy()   # R/h, diagonal
        self.measured = MEASURED_INDEX.astype(np.int64)
        self.angles = ANGLE_MEASUREMENTS.astype(np.int64)
        self.state = np.asarray(state, dtype=float).copy()
        self.covariance = np.asarray(covariance, dtype=float).copy()
        #: The kernel's scratch matrices, made once (its step then allocates no 12 x 12 matrix).
        self.work = kalman_flow_kernel.workspace(len(self.state))
        #: (measured, variance, angles) of each subset of fused rows seen (step_from_inputs).
        self._selections: dict[bytes, tuple] = {}

    def jacobian(self, state: np.ndarray) -> np.ndarray:
        """A of eq 39 for the nominal model."""
        try:
            return rigid_body_kernel.state_jacobian(np.ascontiguousarray(state, float),
                                              self.model.drag, self.model.inverse_mass)
        except ArithmeticError as error:
            raise singular_pitch(error) from None

    def predict(self, tau: np.ndarray, step: float) -> None:
        """Flow 1: eq 36 and eq 37 without their measurement terms."""
        model = self.model
        try:
            self.state, self.covariance = kalman_flow_kernel.predict(
                self.state, self.covariance, tau, step, model.drag, model.inverse_mass,
                model.added_mass, model.current_ned, self.process)
        except ArithmeticError as error:
            raise singular_pitch(error) from None

    def correct(self, measurement: np.ndarray) -> None:
        """Flow 2: the measurement terms of eqs 36-38, solved exactly over the step."""
        self.state, self.covariance = kalman_flow_kernel.correct(
            self.state, self.covariance, np.ascontiguousarray(measurement, float),
            self.variance, self.measured, self.angles)

    def step_from_inputs(self, inputs: list[float], step: float,
                         rows: np.ndarray | None = None) -> list[float]:
        """:meth:`step` from [z, motor commands] (a list of floats, as the FMU holds them): the
        commands clipped to the nominal thrust_max and mapped to tau = B f in the same kernel call,
        x^ and P replaced in place.  ``rows``: fuse only these measurements (ascending
        positions in z; empty: predict only); None, all of them.  Returns the FMU's
        outputs, [x^, diag(P)]."""
        model = self.model
        measured, variance, angles = self.measured, self.variance, self.angles
        if rows is not None:
            selection = self._selections.get(rows.tobytes())
            if selection is None:
                angle_rows = [k for k, j in enumerate(rows) if j in set(self.angles.tolist())]
                selection = self._selections[rows.tobytes()] = (
                    self.measured[rows], self.variance[rows], np.array(angle_rows, dtype=np.int64))
            measured, variance, angles = selection
            inputs = [inputs[j] for j in rows] + inputs[len(self.measured):]
        try:
            return kalman_flow_kernel.filter_step_into(
                self.state, self.covariance, inputs, step, self.thrust_max, model.allocation,
                model.drag, model.inverse_mass, model.added_mass, model.current_ned, self.process,
                variance, measured, angles, self.work)
        except ArithmeticError as error:
            raise singular_pitch(error) from None

    def step(self, tau: np.ndarray, measurement: np.ndarray, step: float) -> None:
        """Flow 1 then flow 2 (as predict, then correct), in one kernel call."""
        model = self.model
        try:
            self.state, self.covariance = kalman_flow_kernel.step(
                self.state, self.covariance, tau, step, np.ascontiguousarray(measurement, float),
                model.drag, model.inverse_mass, model.added_mass, model.current_ned, self.process,
                self.variance, self.measured, self.angles)
        except ArithmeticError as error:
            raise singular_pitch(error) from None
