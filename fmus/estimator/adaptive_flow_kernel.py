"""Kernel: one step of the adaptive EKF (SubjugatorAdaptiveEKF), prediction and update.

The numpy face is fmus/estimator/adaptive_kalman.py (the state layout, why each choice;
the presets are in adaptive_presets.py).  This module holds the exported calls and the analytic Jacobian, written so
that Pythran compiles them (docs/kernels.md); the other equations are its parts, compiled
into its twin with it:

* adaptive_flow_kernel_model.py: the augmented process model f(x, tau) (its docstring
  lists the equations), whose analytic Jacobian A is :func:`jacobian` here;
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
import math

import numpy as np

from ..common.rigid_body_kernel import cos_pitch, rotation_rows, wrap_angle
from .adaptive_flow_kernel_model import (ROLL, VEHICLE, YAW, drag_accelerations, mean_speed, rotation_derivatives,
                                         scaled_coefficients, scaled_derivative)
from .adaptive_flow_kernel_noise import thrust_and_noise
from .adaptive_flow_kernel_prediction import consider_flow, covariance_flow
from .adaptive_flow_kernel_update import joseph_update
from .filter_kernel_loops import matmul


#pythran export jacobian(float[:], float[:], float[:], float[:], float[:], float[:,:] order(C), float[:,:] order(C), int, int[:], int[:], float[:], int, float[:])
def jacobian(x, tau, rigid, added_nominal, drag_nominal, drag_map, added_map,
             i_current, force_dof, force_state, force_decay, coriolis, velocity_variance):
    """(f, A): f(x, tau) of adaptive_flow_kernel_model.derivative and A = df/dx, analytic
    (forward-mode: each intermediate carries its gradient row; paper eq 39 extended to the
    augmented states).  The drag's gain in A is 2 E|nu_r,i| over nu_r,i ~ N(x_i,
    velocity_variance_i) (adaptive_flow_kernel_model.mean_speed): the classical 2 |x_i|
    where the variances are 0."""
    n = x.shape[0]
    ns = drag_map.shape[1]
    dofs = tau.shape[0]              # 6 and 3, read from a shape: Pythran unrolls a loop
    axes = dofs // 2                 # with a literal bound (docs/kernels.md)
    u, v, w, p, q, r = x[0], x[1], x[2], x[3], x[4], x[5]
    phi, theta, psi = x[9], x[10], x[11]
    cth = cos_pitch(theta)
    sphi, cphi, sth = math.sin(phi), math.cos(phi), math.sin(theta)
    rot = rotation_rows(phi, theta, psi)
    d_phi, d_theta, d_psi = rotation_derivatives(phi, theta, psi)
    added = scaled_coefficients(x, added_nominal, added_map)
    drag = scaled_coefficients(x, drag_nominal, drag_map)
    g_added = np.zeros((6, n))
    g_drag = np.zeros((6, n))
    for i in range(dofs):
        for k in range(ns):
            g_added[i, VEHICLE + k] = added[i] * added_map[i, k]
            g_drag[i, VEHICLE + k] = drag[i] * drag_map[i, k]
    vc = np.zeros(3)
    g_vc = np.zeros((3, n))
    if i_current >= 0:
        cn, ce = x[i_current], x[i_current + 1]
        for j in range(axes):
            vc[j] = rot[0][j] * cn + rot[1][j] * ce
            g_vc[j, ROLL] = d_phi[j] * cn + d_phi[3 + j] * ce
            g_vc[j, ROLL + 1] = d_theta[j] * cn + d_theta[3 + j] * ce
            g_vc[j, YAW] = d_psi[j] * cn + d_psi[3 + j] * ce
            g_vc[j, i_current] = rot[0][j]
            g_vc[j, i_current + 1] = rot[1][j]
    vr = np.array([u - vc[0], v - vc[1], w - vc[2], p, q, r])
    g_vr = np.zeros((6, n))
    for j in range(dofs):
        g_vr[j, j] = 1.0
    for j in range(axes):
        g_vr[j] -= g_vc[j]
    force = np.empty(6)
    g_force = np.zeros((6, n))
    for i in range(dofs):
        force[i] = tau[i] - drag[i] * abs(vr[i]) * vr[i]
        g_force[i] = (-abs(vr[i]) * vr[i] * g_drag[i]
                      - 2.0 * drag[i] * mean_speed(vr[i], velocity_variance[i]) * g_vr[i])
    if i_current >= 0:
        c0 = r * vc[1] - q * vc[2]
        c1 = p * vc[2] - r * vc[0]
        c2 = q * vc[0] - p * vc[1]
        g_c0 = r * g_vc[1] - q * g_vc[2]
        g_c0[5] += vc[1]
        g_c0[4] -= vc[2]
        g_c1 = p * g_vc[2] - r * g_vc[0]
        g_c1[3] += vc[2]
        g_c1[5] -= vc[0]
        g_c2 = q * g_vc[0] - p * g_vc[1]
        g_c2[4] += vc[0]
        g_c2[3] -= vc[1]
        force[0] += added[0] * c0
        force[1] += added[1] * c1
        force[2] += added[2] * c2
        g_force[0] += c0 * g_added[0] + added[0] * g_c0
        g_force[1] += c1 * g_added[1] + added[1] * g_c1
        g_force[2] += c2 * g_added[2] + added[2] * g_c2
    for j in range(force_dof.shape[0]):
        force[force_dof[j]] += x[force_state[j]]
        g_force[force_dof[j], force_state[j]] += 1.0
    if coriolis:
        m = rigid
        force[0] -= m[0] * (q * w - r * v)
        force[1] -= m[0] * (r * u - p * w)
        force[2] -= m[0] * (p * v - q * u)
        force[3] -= (m[5] - m[4]) * q * r
        force[4] -= (m[3] - m[5]) * r * p
        force[5] -= (m[4] - m[3]) * p * q
        g_force[0, 4] -= m[0] * w
        g_force[0, 2] -= m[0] * q
        g_force[0, 5] += m[0] * v
        g_force[0, 1] += m[0] * r
        g_force[1, 5] -= m[0] * u
        g_force[1, 0] -= m[0] * r
        g_force[1, 3] += m[0] * w
        g_force[1, 2] += m[0] * p
        g_force[2, 3] -= m[0] * v
        g_force[2, 1] -= m[0] * p
        g_force[2, 4] += m[0] * u
        g_force[2, 0] += m[0] * q
        g_force[3, 4] -= (m[5] - m[4]) * r
        g_force[3, 5] -= (m[5] - m[4]) * q
        g_force[4, 5] -= (m[3] - m[5]) * p
        g_force[4, 3] -= (m[3] - m[5]) * r
        g_force[5, 3] -= (m[4] - m[3]) * q
        g_force[5, 4] -= (m[4] - m[3]) * p
        a = np.empty(3)
        b = np.empty(3)
        g_a = np.zeros((3, n))
        g_b = np.zeros((3, n))
        for j in range(axes):
            a[j] = added[j] * vr[j]
            g_a[j] = vr[j] * g_added[j] + added[j] * g_vr[j]
            b[j] = added[3 + j] * x[3 + j]
            g_b[j] = x[3 + j] * g_added[3 + j]
            g_b[j, 3 + j] += added[3 + j]
        # C_A(nu_r) nu_r = [omega x a ; v_r x a + omega x b], each product by the product rule
        ca = np.empty(6)
        g_ca = np.zeros((6, n))
        ca[0] = q * a[2] - r * a[1]
        g_ca[0] = q * g_a[2] - r * g_a[1]
        g_ca[0, 4] += a[2]
        g_ca[0, 5] -= a[1]
        ca[1] = r * a[0] - p * a[2]
        g_ca[1] = r * g_a[0] - p * g_a[2]
        g_ca[1, 5] += a[0]
        g_ca[1, 3] -= a[2]
        ca[2] = p * a[1] - q * a[0]
        g_ca[2] = p * g_a[1] - q * g_a[0]
        g_ca[2, 3] += a[1]
        g_ca[2, 4] -= a[0]
        ca[3] = vr[1] * a[2] - vr[2] * a[1] + q * b[2] - r * b[1]
        g_ca[3] = (a[2] * g_vr[1] + vr[1] * g_a[2] - a[1] * g_vr[2] - vr[2] * g_a[1]
                   + q * g_b[2] - r * g_b[1])
        g_ca[3, 4] += b[2]
        g_ca[3, 5] -= b[1]
        ca[4] = vr[2] * a[0] - vr[0] * a[2] + r * b[0] - p * b[2]
        g_ca[4] = (a[0] * g_vr[2] + vr[2] * g_a[0] - a[2] * g_vr[0] - vr[0] * g_a[2]
                   + r * g_b[0] - p * g_b[2])
        g_ca[4, 5] += b[0]
        g_ca[4, 3] -= b[2]
        ca[5] = vr[0] * a[1] - vr[1] * a[0] + p * b[1] - q * b[0]
        g_ca[5] = (a[1] * g_vr[0] + vr[0] * g_a[1] - a[0] * g_vr[1] - vr[1] * g_a[0]
                   + p * g_b[1] - q * g_b[0])
        g_ca[5, 3] += b[1]
        g_ca[5, 4] -= b[0]
        for i in range(dofs):
            force[i] -= ca[i]
            g_force[i] -= g_ca[i]
    f = np.zeros(n)
    jac = np.zeros((n, n))
    for i in range(dofs):
        mass = rigid[i] + added[i]
        f[i] = force[i] / mass
        jac[i] = g_force[i] / mass - (force[i] / (mass * mass)) * g_added[i]
    # paper eq 3, position rate R nu_1, and its derivatives (paper eq 39, kinematic rows)
    for i in range(axes):
        f[6 + i] = rot[i][0] * u + rot[i][1] * v + rot[i][2] * w
        for j in range(axes):
            jac[6 + i, j] = rot[i][j]
        jac[6 + i, ROLL] = d_phi[3 * i] * u + d_phi[3 * i + 1] * v + d_phi[3 * i + 2] * w
        jac[6 + i, ROLL + 1] = d_theta[3 * i] * u + d_theta[3 * i + 1] * v + d_theta[3 * i + 2] * w
        jac[6 + i, YAW] = d_psi[3 * i] * u + d_psi[3 * i + 1] * v + d_psi[3 * i + 2] * w
    # paper eq 5, Euler-angle rates T nu_2
    tth = sth / cth
    rate_a = sphi * q + cphi * r
    rate_b = cphi * q - sphi * r
    f[9] = p + rate_a * tth
    f[10] = rate_b
    f[11] = rate_a / cth
    jac[9, 3] = 1.0
    jac[9, 4] = sphi * tth
    jac[9, 5] = cphi * tth
    jac[9, ROLL] = rate_b * tth
    jac[9, ROLL + 1] = rate_a / (cth * cth)
    jac[10, 4] = cphi
    jac[10, 5] = -sphi
    jac[10, ROLL] = -rate_a
    jac[11, 4] = sphi / cth
    jac[11, 5] = cphi / cth
    jac[11, ROLL] = rate_b / cth
    jac[11, ROLL + 1] = rate_a * sth / (cth * cth)
    for j in range(force_dof.shape[0]):             # Gauss-Markov forces: b_dot = -b / T
        f[force_state[j]] = -force_decay[j] * x[force_state[j]]
        jac[force_state[j], force_state[j]] = -force_decay[j]
    return f, jac


#pythran export update(float[:], float[:,:] order(C), float[:], int[:], int[:], float[:], int[:], float[:], float[:,:] order(C))
def update(x, p, z, state_index, bias_index, variance, wrap, gain_mask, sensitivity):
    """Flow 2, the measurement update with the samples z in Joseph form
    (adaptive_flow_kernel_update.joseph_update).  Returns x+, P+, the normalised
    innovation squared r' S^-1 r and S+."""
    return joseph_update(x, p, z, state_index, bias_index, variance, wrap, gain_mask, sensitivity)


#pythran export predict(float[:], float[:,:] order(C), float[:], float[:], float, float[:], float[:], float[:], float[:,:] order(C), float[:,:] order(C), int, int[:], int[:], float[:], int, int, float[:,:] order(C), float, float, float[:], float, float, float[:,:] order(C), int[:])
def predict(x, p, forces, thrust, h, rigid, added_nominal, drag_nominal, drag_map, added_map,
            i_current, force_dof, force_state, force_decay, coriolis, statistical_drag, allocation, thrust_max,
            lag, q_diagonal, thrust_uncertainty, thrust_error_time, sensitivity, consider_dof):
    """Flow 1 (paper eqs 36-37 without their measurement terms), in one call: tau, the
    lag and G Q G' (adaptive_flow_kernel_noise.thrust_and_noise), one classical RK4 step
    of the mean, the covariance flow (adaptive_flow_kernel_prediction.covariance_flow) with
    A (:func:`jacobian`) held at x(t), its drag gains statistically linearised over P's
    velocity variances if ``statistical_drag``, and the consider sensitivity
    (consider_flow; n x 0 without consider parameters).  Returns x,
    P, the lag's state and S.  (The FMU calls :func:`step`, which runs this, then update
    and outputs.)"""
    tau, new_thrust, q = thrust_and_noise(forces, thrust, h, allocation, thrust_max, lag, x, rigid,
                                          added_nominal, added_map, q_diagonal, thrust_uncertainty,
                                          thrust_error_time)
    n = x.shape[0]
    velocity_variance = np.zeros(tau.shape[0])
    if statistical_drag:
        for i in range(tau.shape[0]):
            velocity_variance[i] = p[i, i]
    k1, a = jacobian(x, tau, rigid, added_nominal, drag_nominal, drag_map, added_map,
                     i_current, force_dof, force_state, force_decay, coriolis, velocity_variance)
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
    k2 = scaled_derivative(stage, tau, rigid, added, drag, i_current, force_dof, force_state, force_decay,
                           coriolis)
    stage[:] = x + (0.5 * h) * k2
    k3 = scaled_derivative(stage, tau, rigid, added, drag, i_current, force_dof, force_state, force_decay,
                           coriolis)
    stage[:] = x + h * k3
    k4 = scaled_derivative(stage, tau, rigid, added, drag, i_current, force_dof, force_state, force_decay,
                           coriolis)
    new_x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    new_x[ROLL] = wrap_angle(new_x[ROLL])
    new_x[YAW] = wrap_angle(new_x[YAW])
    decay = np.zeros(n)
    for j in range(force_dof.shape[0]):
        decay[force_state[j]] = force_decay[j]
    return new_x, covariance_flow(a, p, q, h, decay), new_thrust, new_sensitivity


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


#pythran export step(float[:], float[:,:] order(C), float[:], float[:], float, float[:], float[:], float[:], float[:,:] order(C), float[:,:] order(C), int, int[:], int[:], float[:], int, int, float[:,:] order(C), float, float, float[:], float, float, float[:,:] order(C), int[:], float[:], int[:], int[:], int[:], float[:], int[:], float[:], float[:,:] order(C), int[:], float[:])
def step(x, p, forces, thrust, h, rigid, added_nominal, drag_nominal, drag_map, added_map,
         i_current, force_dof, force_state, force_decay, coriolis, statistical_drag, allocation, thrust_max,
         lag, q_diagonal, thrust_uncertainty, thrust_error_time, sensitivity, consider_dof,
         measurement, rows, state_index, bias_index, variance, wrap, gain_mask,
         consider_covariance, take, present):
    """One filter step in one call from Python: :func:`predict`, then :func:`update` with
    the samples measurement[rows] if there are any, then :func:`outputs`.  Returns x, P,
    the lag's state, S, the NIS and the published vector."""
    x, p, thrust, sensitivity = predict(x, p, forces, thrust, h, rigid, added_nominal, drag_nominal,
                                        drag_map, added_map, i_current, force_dof, force_state, force_decay,
                                        coriolis, statistical_drag, allocation, thrust_max, lag, q_diagonal,
                                        thrust_uncertainty, thrust_error_time, sensitivity, consider_dof)
    nis = 0.0
    if rows.shape[0] > 0:
        z = np.empty(rows.shape[0])
        for j in range(rows.shape[0]):
            z[j] = measurement[rows[j]]
        x, p, nis, sensitivity = update(x, p, z, state_index, bias_index, variance, wrap, gain_mask,
                                        sensitivity)
    return x, p, thrust, sensitivity, nis, outputs(x, p, sensitivity, consider_covariance, take, present, nis)
