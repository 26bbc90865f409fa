"""Kernel part: the adaptive EKF's augmented process model f(x, tau) (adaptive_flow_kernel.py).

Part of adaptive_flow_kernel.py, compiled into its twin (no exports of its own).  The
numpy face is fmus/estimator/adaptive_kalman.py (the state layout, why each choice; the
presets are in adaptive_presets.py).

State x = [nu (u v w p q r) | eta (x y z phi theta psi) | theta (log scales) |
           c (north, east current, if estimated) | biases ...] (paper eq 2 plus
the augmentation).  The augmented states are constants (the log scales), random
walks (the current, whose mean is unknown, and the biases: their rates are zero), or
first-order Gauss-Markov forces (the shaping filter of a band-limited disturbance,
b_dot = -b / T + white noise: their rate is -decay b, decay = 1 / T; Brown and Hwang,
Introduction to Random Signals and Applied Kalman Filtering, 4th ed., 2012, sec. 2.9).

Process model per DOF i (paper eqs 9-11 with diagonal M and D, augmented):

    (m_i + sa_i a_i) nu_dot_i = tau_i + b_i - sd_i d_i |nu_r,i| nu_r,i + sa_i a_i nu_c_dot_i
                                - [C_RB(nu) nu + C_A(nu_r) nu_r]_i       (if coriolis)
    sa = exp(added_map theta), sd = exp(drag_map theta)                    (log-scale states)
    nu_r = nu - [R' c ; 0] (paper eq 7; Fossen 2011 eq 8.157)
    nu_c_dot = [-omega x R' c ; 0] (Fossen 2011 eq 8.141, c constant in NED)
    C_RB(nu) nu = [m omega x v ; omega x (I omega)]    (Fossen 2011 eq 3.46, diagonal M_RB)
    C_A(nu_r) nu_r = [omega x a ; v_r x a + omega x b], [a ; b] = sa M_A nu_r  (Fossen 2011 eq 6.43)
    eta_dot = J(eta) nu                                  (paper eq 3: R of eq 4, T of eq 5)

Its analytic Jacobian is adaptive_flow_kernel.jacobian, in the kernel itself: exported
from a wrapper around a function of a part, it took Pythran's front end 44 s instead of
34, and g++ longer too.
"""
import math

import numpy as np

from ..common.rigid_body_kernel import cos_pitch, rotation_rows

VEHICLE = 12                          # the paper's states (eq 2) come first
ROLL = 9
YAW = 11


def rotation_derivatives(phi, theta, psi):
    """dR/dphi, dR/dtheta, dR/dpsi of R (paper eq 4), each as nine entries, row by row."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    d_phi = (0.0, cp * st * cf + sp * sf, sp * cf - cp * sf * st,
             0.0, -cp * sf + cf * st * sp, -st * sp * sf - cp * cf,
             0.0, ct * cf, -ct * sf)
    d_theta = (-cp * st, cp * ct * sf, cp * cf * ct,
               -sp * st, sf * ct * sp, ct * sp * cf,
               -ct, -st * sf, -st * cf)
    d_psi = (-sp * ct, -sp * st * sf - cp * cf, cp * sf - sp * cf * st,
             cp * ct, -sp * cf + sf * st * cp, st * cp * cf + sp * sf,
             0.0, 0.0, 0.0)
    return d_phi, d_theta, d_psi


def scaled_coefficients(x, nominal, scale_map):
    """nominal_i exp(sum_k scale_map[i, k] theta_k): the added mass or drag of the
    log-scale states (theta = x[12:12 + k])."""
    out = np.empty(nominal.shape[0])
    for i in range(out.shape[0]):       # (a bound from a shape: a literal one is unrolled)
        exponent = 0.0
        for k in range(scale_map.shape[1]):
            exponent += scale_map[i, k] * x[VEHICLE + k]
        out[i] = nominal[i] * math.exp(exponent)
    return out


def mean_speed(mean, variance):
    """E|v| of v ~ N(mean, variance): |mean| when variance is 0.  Its double is the
    statistically linearised gain of the quadratic drag |v| v (Gelb, Applied Optimal
    Estimation, 1974, sec. 6.2): d/dv (|v| v) = 2 |v| is 0 at v = 0, where the drag of a
    velocity that the filter knows only to sigma still damps its error."""
    if variance <= 0.0:
        return abs(mean)
    sigma = math.sqrt(variance)
    return (sigma * math.sqrt(2.0 / math.pi) * math.exp(-0.5 * mean * mean / variance)
            + mean * math.erf(mean / (sigma * math.sqrt(2.0))))


def current_in_body(x, rot, i_current):
    """R' [c_n c_e 0], the current in the body frame (Fossen 2011 eq 8.157); 0 without
    current states."""
    vc0, vc1, vc2 = 0.0, 0.0, 0.0
    if i_current >= 0:
        cn, ce = x[i_current], x[i_current + 1]
        vc0 = rot[0][0] * cn + rot[1][0] * ce
        vc1 = rot[0][1] * cn + rot[1][1] * ce
        vc2 = rot[0][2] * cn + rot[1][2] * ce
    return vc0, vc1, vc2


def drag_accelerations(x, rigid, added, drag, i_current):
    """-sd_i d_i |nu_r,i| nu_r,i / (m_i + sa_i a_i): the drag term of f_i, which is
    df_i/dtheta_c for a drag log scale theta_c of DOF i at theta_c = 0 (the consider
    parameters' column of A, adaptive_flow_kernel_prediction.consider_flow); ``added``, ``drag``: x's
    (:func:`scaled_coefficients`)."""
    rot = rotation_rows(x[9], x[10], x[11])
    vc0, vc1, vc2 = current_in_body(x, rot, i_current)
    vr = np.array([x[0] - vc0, x[1] - vc1, x[2] - vc2, x[3], x[4], x[5]])
    out = np.empty(rigid.shape[0])
    for i in range(out.shape[0]):
        out[i] = (-abs(vr[i]) * vr[i] * drag[i]) / (rigid[i] + added[i])
    return out


def derivative(x, tau, rigid, added_nominal, drag_nominal, drag_map, added_map,
               i_current, force_dof, force_state, force_decay, coriolis):
    """f(x, tau) of the augmented process model (module docstring)."""
    return scaled_derivative(x, tau, rigid, scaled_coefficients(x, added_nominal, added_map),
                             scaled_coefficients(x, drag_nominal, drag_map), i_current, force_dof,
                             force_state, force_decay, coriolis)


def scaled_derivative(x, tau, rigid, added, drag, i_current, force_dof, force_state, force_decay, coriolis):
    """:func:`derivative` with the added mass and drag of x's log scales given: the RK4
    stages of a step share them (the scales' rates are 0, so every stage has x's)."""
    u, v, w, p, q, r = x[0], x[1], x[2], x[3], x[4], x[5]
    phi, theta, psi = x[9], x[10], x[11]
    cth = cos_pitch(theta)
    sphi, cphi, sth = math.sin(phi), math.cos(phi), math.sin(theta)
    rot = rotation_rows(phi, theta, psi)
    vc0, vc1, vc2 = current_in_body(x, rot, i_current)
    vr = np.array([u - vc0, v - vc1, w - vc2, p, q, r])
    dofs = tau.shape[0]                                     # 6, from a shape: not unrolled
    force = np.empty(dofs)
    for i in range(dofs):
        force[i] = tau[i] - drag[i] * abs(vr[i]) * vr[i]     # paper eqs 8, 11
    if i_current >= 0:                                      # + sa a nu_c_dot (eq 8.141)
        force[0] += added[0] * (r * vc1 - q * vc2)
        force[1] += added[1] * (p * vc2 - r * vc0)
        force[2] += added[2] * (q * vc0 - p * vc1)
    for j in range(force_dof.shape[0]):
        force[force_dof[j]] += x[force_state[j]]
    if coriolis:
        m = rigid
        force[0] -= m[0] * (q * w - r * v)                  # C_RB(nu) nu, Fossen 2011 eq 3.46
        force[1] -= m[0] * (r * u - p * w)
        force[2] -= m[0] * (p * v - q * u)
        force[3] -= (m[5] - m[4]) * q * r
        force[4] -= (m[3] - m[5]) * r * p
        force[5] -= (m[4] - m[3]) * p * q
        a0, a1, a2 = added[0] * vr[0], added[1] * vr[1], added[2] * vr[2]   # C_A(nu_r) nu_r, eq 6.43
        b0, b1, b2 = added[3] * p, added[4] * q, added[5] * r
        force[0] -= q * a2 - r * a1
        force[1] -= r * a0 - p * a2
        force[2] -= p * a1 - q * a0
        force[3] -= vr[1] * a2 - vr[2] * a1 + q * b2 - r * b1
        force[4] -= vr[2] * a0 - vr[0] * a2 + r * b0 - p * b2
        force[5] -= vr[0] * a1 - vr[1] * a0 + p * b1 - q * b0
    out = np.zeros(x.shape[0])
    for i in range(dofs):
        out[i] = force[i] / (rigid[i] + added[i])
    for i in range(dofs // 2):                              # paper eq 3: R nu_1
        out[6 + i] = rot[i][0] * u + rot[i][1] * v + rot[i][2] * w
    tth = sth / cth                                         # paper eq 5: T nu_2
    out[9] = p + (sphi * q + cphi * r) * tth
    out[10] = cphi * q - sphi * r
    out[11] = (sphi * q + cphi * r) / cth
    for j in range(force_dof.shape[0]):                     # Gauss-Markov forces decay (biases: 0)
        out[force_state[j]] = -force_decay[j] * x[force_state[j]]
    return out                                              # other augmented states: x_dot = 0 (+ white noise)
