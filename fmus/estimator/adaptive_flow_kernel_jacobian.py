"""Kernel part: the analytic Jacobian A = df/dx of the adaptive EKF's process model.

Part of adaptive_flow_kernel.py, compiled into its twin (no exports of its own; the
kernel exports it as ``jacobian``).  The model is adaptive_flow_kernel_model.py; here each
intermediate of f carries its gradient row (forward mode), so f and A come from one pass.
"""
import math

import numpy as np

from ..common.rigid_body_kernel import cos_pitch, rotation_rows
from .adaptive_flow_kernel_model import ROLL, VEHICLE, YAW, rotation_derivatives, scaled_coefficients


def process_jacobian(x, tau, rigid, added_nominal, drag_nominal, drag_map, added_map,
                     i_current, force_dof, force_state, coriolis):
    """(f, A): f(x, tau) and A = df/dx of adaptive_flow_kernel_model.derivative, analytic (forward-mode: each intermediate
    carries its gradient row; paper eq 39 extended to the augmented states)."""
    n = x.shape[0]
    ns = drag_map.shape[1]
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
    for i in range(6):
        for k in range(ns):
            g_added[i, VEHICLE + k] = added[i] * added_map[i, k]
            g_drag[i, VEHICLE + k] = drag[i] * drag_map[i, k]
    vc = np.zeros(3)
    g_vc = np.zeros((3, n))
    if i_current >= 0:
        cn, ce = x[i_current], x[i_current + 1]
        for j in range(3):
            vc[j] = rot[0][j] * cn + rot[1][j] * ce
            g_vc[j, ROLL] = d_phi[j] * cn + d_phi[3 + j] * ce
            g_vc[j, ROLL + 1] = d_theta[j] * cn + d_theta[3 + j] * ce
            g_vc[j, YAW] = d_psi[j] * cn + d_psi[3 + j] * ce
            g_vc[j, i_current] = rot[0][j]
            g_vc[j, i_current + 1] = rot[1][j]
    vr = np.array([u - vc[0], v - vc[1], w - vc[2], p, q, r])
    g_vr = np.zeros((6, n))
    for j in range(6):
        g_vr[j, j] = 1.0
    for j in range(3):
        g_vr[j] -= g_vc[j]
    force = np.empty(6)
    g_force = np.zeros((6, n))
    for i in range(6):
        force[i] = tau[i] - drag[i] * abs(vr[i]) * vr[i]
        g_force[i] = -abs(vr[i]) * vr[i] * g_drag[i] - 2.0 * drag[i] * abs(vr[i]) * g_vr[i]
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
        for j in range(3):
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
        for i in range(6):
            force[i] -= ca[i]
            g_force[i] -= g_ca[i]
    f = np.zeros(n)
    jac = np.zeros((n, n))
    for i in range(6):
        mass = rigid[i] + added[i]
        f[i] = force[i] / mass
        jac[i] = g_force[i] / mass - (force[i] / (mass * mass)) * g_added[i]
    # paper eq 3, position rate R nu_1, and its derivatives (paper eq 39, kinematic rows)
    for i in range(3):
        f[6 + i] = rot[i][0] * u + rot[i][1] * v + rot[i][2] * w
        for j in range(3):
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
    return f, jac
