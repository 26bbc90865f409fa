"""Kernel: one step of the adaptive EKF (SubjugatorAdaptiveEKF), prediction and update.

The numpy face is fmus/estimator/adaptive_kalman.py (the state layout, the presets, why
each choice).  This module holds the exported calls, written so that Pythran compiles
them (docs/kernels.md); the equations are its parts, compiled into its twin with it:

* adaptive_flow_kernel_model.py: the augmented process model f(x, tau) (its docstring
  lists the equations), and adaptive_flow_kernel_jacobian.py its analytic Jacobian A;
* adaptive_flow_kernel_noise.py: the forces through the thruster lag, and G Q G';
* adaptive_flow_kernel_prediction.py: the transition e^{A h}, the covariance flow and
  the consider sensitivity;
* adaptive_flow_kernel_update.py: the measurement update in Joseph form;
* filter_kernel_loops.py: the written-out products and solve (the twin has no BLAS).

``predict``, ``update``, ``outputs``, ``jacobian`` and ``step`` are exported (each
``float[:,:]`` argument ``order(C)``: Pythran otherwise compiles every C/Fortran-order
combination, and the first build of this kernel took over six minutes of g++).
Consider parameters (Bierman's consider analysis, fmus/estimator/adaptive_kalman.py)
ride along: their sensitivity S is propagated by ``predict`` and ``update`` (an n x 0
array when a preset has none), and ``outputs`` publishes with the covariance
P + S Sigma_c S'.
"""
import numpy as np

from ..common.rigid_body_kernel import wrap_angle
from .adaptive_flow_kernel_jacobian import process_jacobian
from .adaptive_flow_kernel_model import ROLL, VEHICLE, YAW, drag_accelerations, scaled_coefficients, scaled_derivative
from .adaptive_flow_kernel_noise import thrust_and_noise
from .adaptive_flow_kernel_prediction import consider_flow, covariance_flow
from .adaptive_flow_kernel_update import joseph_update
from .filter_kernel_loops import matmul


#pythran export jacobian(float[:], float[:], float[:], float[:], float[:], float[:,:] order(C), float[:,:] order(C), int, int[:], int[:], int)
def jacobian(x, tau, rigid, added_nominal, drag_nominal, drag_map, added_map,
             i_current, force_dof, force_state, coriolis):
    """(f, A): the process model f(x, tau) and its Jacobian A = df/dx, analytic
    (adaptive_flow_kernel_jacobian.process_jacobian; paper eq 39 extended to the
    augmented states)."""
    return process_jacobian(x, tau, rigid, added_nominal, drag_nominal, drag_map, added_map,
                            i_current, force_dof, force_state, coriolis)


#pythran export update(float[:], float[:,:] order(C), float[:], int[:], int[:], float[:], int[:], float[:], float[:,:] order(C))
def update(x, p, z, state_index, bias_index, variance, wrap, gain_mask, sensitivity):
    """Flow 2, the measurement update with the samples z in Joseph form
    (adaptive_flow_kernel_update.joseph_update).  Returns x+, P+, the normalised
    innovation squared r' S^-1 r and S+."""
    return joseph_update(x, p, z, state_index, bias_index, variance, wrap, gain_mask, sensitivity)


#pythran export predict(float[:], float[:,:] order(C), float[:], float[:], float, float[:], float[:], float[:], float[:,:] order(C), float[:,:] order(C), int, int[:], int[:], int, float[:,:] order(C), float, float, float[:], float, float, float[:,:] order(C), int[:])
def predict(x, p, forces, thrust, h, rigid, added_nominal, drag_nominal, drag_map, added_map,
            i_current, force_dof, force_state, coriolis, allocation, thrust_max, lag, q_diagonal,
            thrust_uncertainty, thrust_error_time, sensitivity, consider_dof):
    """Flow 1 (paper eqs 36-37 without their measurement terms), in one call: tau, the
    lag and G Q G' (adaptive_flow_kernel_noise.thrust_and_noise), one classical RK4 step
    of the mean, the covariance flow (adaptive_flow_kernel_prediction.covariance_flow) with
    A (:func:`jacobian`) held at x(t), and the consider sensitivity (consider_flow; n x 0
    without consider parameters).  Returns x,
    P, the lag's state and S.  (The FMU calls :func:`step`, which runs this, then update
    and outputs.)"""
    tau, new_thrust, q = thrust_and_noise(forces, thrust, h, allocation, thrust_max, lag, x, rigid,
                                          added_nominal, added_map, q_diagonal, thrust_uncertainty,
                                          thrust_error_time)
    k1, a = process_jacobian(x, tau, rigid, added_nominal, drag_nominal, drag_map, added_map,
                             i_current, force_dof, force_state, coriolis)
    n = x.shape[0]
    # x's added mass and drag, for the consider analysis and the RK4 stages, whose log
    # scales are x's (their rates are 0: x + c h 0 is x): computed once.
    added = scaled_coefficients(x, added_nominal, added_map)
    drag = scaled_coefficients(x, drag_nominal, drag_map)
    new_sensitivity = sensitivity.copy()
    if sensitivity.shape[1] > 0:
        new_sensitivity = consider_flow(a, sensitivity, drag_accelerations(x, rigid, added, drag, i_current),
                                        consider_dof, h)
    stage = np.empty(n)                               # (plain arrays: one instantiation of derivative)
    stage[:] = x + (0.5 * h) * k1
    k2 = scaled_derivative(stage, tau, rigid, added, drag, i_current, force_dof, force_state, coriolis)
    stage[:] = x + (0.5 * h) * k2
    k3 = scaled_derivative(stage, tau, rigid, added, drag, i_current, force_dof, force_state, coriolis)
    stage[:] = x + h * k3
    k4 = scaled_derivative(stage, tau, rigid, added, drag, i_current, force_dof, force_state, coriolis)
    new_x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    new_x[ROLL] = wrap_angle(new_x[ROLL])
    new_x[YAW] = wrap_angle(new_x[YAW])
    return new_x, covariance_flow(a, p, q, h), new_thrust, new_sensitivity


#pythran export outputs(float[:], float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), int[:], float[:], float)
def outputs(x, p, sensitivity, consider_covariance, take, present, nis):
    """The published vector: x_1..12, the variances 1..12, the 66 correlations
    C_ij / (s_i s_j) of the vehicle states (i < j, row by row), the augmented values
    x[take] and sigmas s[take] times ``present`` (0 where absent), the NIS; with the
    reported covariance C = P + S Sigma_c S' (consider analysis; C = P without consider
    parameters), s_i = sqrt(C_ii), only its published entries computed."""
    n = x.shape[0]
    k = sensitivity.shape[1]
    weighted = matmul(sensitivity, consider_covariance)       # S Sigma_c
    variance = np.empty(n)
    for i in range(n):
        extra = 0.0
        for c in range(k):
            extra += weighted[i, c] * sensitivity[i, c]
        variance[i] = p[i, i] + extra
    sigma = np.sqrt(variance)
    count = take.shape[0]
    rho = np.empty(VEHICLE * (VEHICLE - 1) // 2)
    vehicle = x[:VEHICLE]                           # (a bound from a shape, as in transition_top;
    rows = vehicle.shape[0]                         # in x[:VEHICLE].shape, Pythran 0.19 would leave
                                                    # the imported VEHICLE unbound)
    first = 0                                       # (no counter carried across the pairs: Pythran's
    for i in range(rows):                           # range analysis of one took over a minute)
        for j in range(i + 1, rows):
            extra = 0.0
            for c in range(k):
                extra += weighted[i, c] * sensitivity[j, c]
            rho[first + j - i - 1] = (p[i, j] + extra) / (sigma[i] * sigma[j])
        first += VEHICLE - 1 - i
    augmented = np.empty(2 * count)
    for t in range(count):
        augmented[t] = x[take[t]] * present[t]
        augmented[count + t] = sigma[take[t]] * present[t]
    return np.concatenate((x[:VEHICLE], variance[:VEHICLE], rho, augmented, np.array([nis])))


#pythran export step(float[:], float[:,:] order(C), float[:], float[:], float, float[:], float[:], float[:], float[:,:] order(C), float[:,:] order(C), int, int[:], int[:], int, float[:,:] order(C), float, float, float[:], float, float, float[:,:] order(C), int[:], float[:], int[:], int[:], int[:], float[:], int[:], float[:], float[:,:] order(C), int[:], float[:])
def step(x, p, forces, thrust, h, rigid, added_nominal, drag_nominal, drag_map, added_map,
         i_current, force_dof, force_state, coriolis, allocation, thrust_max, lag, q_diagonal,
         thrust_uncertainty, thrust_error_time, sensitivity, consider_dof,
         measurement, rows, state_index, bias_index, variance, wrap, gain_mask,
         consider_covariance, take, present):
    """One filter step in one call from Python: :func:`predict`, then :func:`update` with
    the samples measurement[rows] if there are any, then :func:`outputs`.  Returns x, P,
    the lag's state, S, the NIS and the published vector."""
    x, p, thrust, sensitivity = predict(x, p, forces, thrust, h, rigid, added_nominal, drag_nominal,
                                        drag_map, added_map, i_current, force_dof, force_state, coriolis,
                                        allocation, thrust_max, lag, q_diagonal, thrust_uncertainty,
                                        thrust_error_time, sensitivity, consider_dof)
    nis = 0.0
    if rows.shape[0] > 0:
        z = np.empty(rows.shape[0])
        for j in range(rows.shape[0]):
            z[j] = measurement[rows[j]]
        x, p, nis, sensitivity = update(x, p, z, state_index, bias_index, variance, wrap, gain_mask,
                                        sensitivity)
    return x, p, thrust, sensitivity, nis, outputs(x, p, sensitivity, consider_covariance, take, present, nis)
