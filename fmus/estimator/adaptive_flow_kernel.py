"""Kernel: one step of the adaptive EKF (SubjugatorAdaptiveEKF), prediction and update.

The numpy face is fmus/estimator/adaptive_kalman.py (the state layout, the
presets, why each choice); this module holds the equations, written so that
Pythran compiles them (docs/kernels.md): the augmented process model and its
analytic Jacobian, the RK4 step of the mean, the covariance flow, and the
measurement update in Joseph form.

State x = [nu (u v w p q r) | eta (x y z phi theta psi) | theta (log scales) |
           c (north, east current, if estimated) | biases ...] (paper eq 2 plus
the augmentation).  The augmented states are constants (the log scales) or random
walks (the current, whose mean is unknown, and the biases): their rows of A are zero,
which ``transition_top`` and ``covariance_flow`` rely on.  ``predict``, ``update``,
``outputs`` and ``jacobian`` are exported (each ``float[:,:]`` argument ``order(C)``:
Pythran otherwise compiles every C/Fortran-order combination, and the first build of
this kernel took over six minutes of g++).

The products are written for the structure of A (docs/kernels.md, "No BLAS"): they skip
zero entries of their left operand, and the 12 x 12 transition works on the 9 states
whose columns of A are not zero (the positions enter no rate).  Consider parameters
(Bierman's consider analysis, fmus/estimator/adaptive_kalman.py) ride along: their
sensitivity S is propagated by ``predict`` and ``update`` (an n x 0 array when a preset
has none), and ``outputs`` publishes with the covariance P + S Sigma_c S'.

Process model per DOF i (paper eqs 9-11 with diagonal M and D, augmented):

    (m_i + sa_i a_i) nu_dot_i = tau_i + b_i - sd_i d_i |nu_r,i| nu_r,i + sa_i a_i nu_c_dot_i
                                - [C_RB(nu) nu + C_A(nu_r) nu_r]_i       (if coriolis)
    sa = exp(added_map theta), sd = exp(drag_map theta)                    (log-scale states)
    nu_r = nu - [R' c ; 0] (paper eq 7; Fossen 2011 eq 8.157)
    nu_c_dot = [-omega x R' c ; 0] (Fossen 2011 eq 8.141, c constant in NED)
    C_RB(nu) nu = [m omega x v ; omega x (I omega)]    (Fossen 2011 eq 3.46, diagonal M_RB)
    C_A(nu_r) nu_r = [omega x a ; v_r x a + omega x b], [a ; b] = sa M_A nu_r  (Fossen 2011 eq 6.43)
    eta_dot = J(eta) nu                                  (paper eq 3: R of eq 4, T of eq 5)
"""
import math

import numpy as np

from ..common.rigid_body_kernel import cos_pitch, rotation_rows, wrap_angle

ROUND_OFF = 2.220446049250313e-16     # np.finfo(float).eps
VEHICLE = 12                          # the paper's states (eq 2) come first
ROLL = 9
YAW = 11


def matmul(a, b):
    """a @ b written out, skipping the zero entries of a: the twin is built without
    BLAS, and the left operands here are sparse (A: rows 12.. and the position columns
    zero; Phi's top rows; the gain's consider rows).  Interpreted,
    fmus/estimator/adaptive_kalman.py puts numpy's matmul in its place.  Like
    kalman_flow_kernel.product_into, not imported from there: Pythran 0.19 cannot compile an
    import from a kernel that itself imports relatively ("Unbound identifier solve_spd",
    docs/kernels.md).  Callers pass plain contiguous arrays (:func:`transposed`), never
    views."""
    product = np.zeros((a.shape[0], b.shape[1]))
    add_product(product, a, b)
    return product


def add_product(product, a, b):
    """product += a @ b, in place, in :func:`matmul`'s order (which starts from zeros)."""
    for i in range(a.shape[0]):
        for k in range(a.shape[1]):
            a_ik = a[i, k]
            if a_ik != 0.0:
                for j in range(b.shape[1]):
                    product[i, j] += a_ik * b[k, j]


def transposed(m):
    """m' as a new C-contiguous array (a transposed view inside an expression
    miscompiles, docs/kernels.md)."""
    return np.ascontiguousarray(m.T)


def solve_spd(s, b):
    """s^-1 b for a symmetric positive definite s (the innovation covariance), by
    Gauss-Jordan elimination without pivoting, stable for such s (Golub and Van
    Loan, Matrix Computations, 4th ed., 4.2), in place on copies: each column of b
    is solved by the same operations whatever the other columns (so the consider
    columns leave the filter's alone).  Interpreted, numpy's solver."""
    a = s.copy()
    x = b.copy()
    m = a.shape[0]
    columns = x.shape[1]
    for k in range(m):
        pivot = a[k, k]
        for j in range(k + 1, m):
            a[k, j] = a[k, j] / pivot
        for j in range(columns):
            x[k, j] = x[k, j] / pivot
        for i in range(m):
            factor = a[i, k]
            if i != k and factor != 0.0:
                for j in range(k + 1, m):
                    a[i, j] -= factor * a[k, j]
                for j in range(columns):
                    x[i, j] -= factor * x[k, j]
    return x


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
    out = np.empty(6)
    for i in range(6):
        exponent = 0.0
        for k in range(scale_map.shape[1]):
            exponent += scale_map[i, k] * x[VEHICLE + k]
        out[i] = nominal[i] * math.exp(exponent)
    return out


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
    parameters' column of A; module docstring); ``added``, ``drag``: x's
    (:func:`scaled_coefficients`)."""
    rot = rotation_rows(x[9], x[10], x[11])
    vc0, vc1, vc2 = current_in_body(x, rot, i_current)
    vr = np.array([x[0] - vc0, x[1] - vc1, x[2] - vc2, x[3], x[4], x[5]])
    out = np.empty(6)
    for i in range(6):
        out[i] = (-abs(vr[i]) * vr[i] * drag[i]) / (rigid[i] + added[i])
    return out


def derivative(x, tau, rigid, added_nominal, drag_nominal, drag_map, added_map,
               i_current, force_dof, force_state, coriolis):
    """f(x, tau) of the augmented process model (module docstring)."""
    return scaled_derivative(x, tau, rigid, scaled_coefficients(x, added_nominal, added_map),
                             scaled_coefficients(x, drag_nominal, drag_map), i_current, force_dof,
                             force_state, coriolis)


def scaled_derivative(x, tau, rigid, added, drag, i_current, force_dof, force_state, coriolis):
    """:func:`derivative` with the added mass and drag of x's log scales given: the RK4
    stages of a step share them (the scales' rates are 0, so every stage has x's)."""
    u, v, w, p, q, r = x[0], x[1], x[2], x[3], x[4], x[5]
    phi, theta, psi = x[9], x[10], x[11]
    cth = cos_pitch(theta)
    sphi, cphi, sth = math.sin(phi), math.cos(phi), math.sin(theta)
    rot = rotation_rows(phi, theta, psi)
    vc0, vc1, vc2 = current_in_body(x, rot, i_current)
    vr = np.array([u - vc0, v - vc1, w - vc2, p, q, r])
    force = np.empty(6)
    for i in range(6):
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
    for i in range(6):
        out[i] = force[i] / (rigid[i] + added[i])
    for i in range(3):                                      # paper eq 3: R nu_1
        out[6 + i] = rot[i][0] * u + rot[i][1] * v + rot[i][2] * w
    tth = sth / cth                                         # paper eq 5: T nu_2
    out[9] = p + (sphi * q + cphi * r) * tth
    out[10] = cphi * q - sphi * r
    out[11] = (sphi * q + cphi * r) / cth
    return out                                              # augmented states: x_dot = 0 (+ white noise)


#pythran export jacobian(float[:], float[:], float[:], float[:], float[:], float[:,:] order(C), float[:,:] order(C), int, int[:], int[:], int)
def jacobian(x, tau, rigid, added_nominal, drag_nominal, drag_map, added_map,
             i_current, force_dof, force_state, coriolis):
    """A = df/dx of :func:`derivative`, analytic (forward-mode: each intermediate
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


def transition_top(a, h):
    """The top block rows [Phi_11, Phi_12] of Phi = e^{A h}, exact to round-off, for an A
    whose rows below 12 are zero (the augmented states are constants or random walks):

        Phi = [[e^{A_11 h}, Psi A_12], [0, I]],   Psi = int_0^h e^{A_11 s} ds.

    A_11's position columns are zero too (no rate depends on x y z, states 6-8), so with
    y = (nu, Theta) (the 9 states 0-5 and 9-11, C = A_yy, B = A_py the position rows)
    A_11 = [[C, 0], [B, 0]] and, exactly,

        e^{A_11 t} = [[e^{C t}, 0], [B Psi_C, I]],   Psi = [[Psi_C, 0], [B Gamma_C, t I]],
        Psi_C = int_0^t e^{C s} ds,   Gamma_C = int_0^t Psi_C(s) ds,

    all from one Taylor series in C (9 x 9): Z_k = (t/k) C Z_{k-1}, e^{C t} = sum Z_k,
    Psi_C = t sum Z_k / (k + 1), Gamma_C = t^2 sum Z_k / ((k + 1)(k + 2)), cut where the
    bound ||A_11 t||^k / k! of the next term is below round-off.  The step is halved
    2^s times (and squared back) only if ||A_11 h||_1 > 1/2, to keep the series free
    of cancellation; at the 10 ms step ||A_11 h||_1 is about 0.04 (8 terms)."""
    n = a.shape[0]
    # Loop bounds come from shapes, not literals: Pythran fully unrolls a loop with static
    # bounds, and the unrolled nests here took its front end from 14 s to over 3 minutes.
    phi_11 = np.zeros((VEHICLE, VEHICLE))
    psi = np.zeros((VEHICLE, VEHICLE))
    c = np.empty((9, 9))                             # C = A_yy
    b = np.empty((3, 9))                             # B = A_py
    rows = phi_11.shape[0]
    moving = c.shape[0]
    positions = b.shape[0]
    c[:6, :6] = a[:6, :6]                            # y = (states 0-5, states 9-11)
    c[:6, 6:] = a[:6, 9:12]
    c[6:, :6] = a[9:12, :6]
    c[6:, 6:] = a[9:12, 9:12]
    b[:, :6] = a[6:9, :6]
    b[:, 6:] = a[6:9, 9:12]
    total = np.sum(np.abs(a[:rows]))                 # the rows jacobian writes (the others are 0)
    if not np.isfinite(total):                       # (np.max would skip a NaN when compiled)
        raise FloatingPointError("the Jacobian A is not finite: the estimate has diverged")
    norm = 0.0                                       # ||A_11||_1, the largest column sum
    for j in range(rows):
        column = 0.0
        for i in range(rows):
            column += abs(a[i, j])
        norm = max(norm, column)
    norm *= h
    squarings = 0
    while norm > 0.5:
        norm *= 0.5
        squarings += 1
    tau = h / (2.0 ** squarings)
    term = np.eye(moving)
    phi_c = np.eye(moving)
    psi_c = np.eye(moving)                           # Psi_C / tau = sum Z_k / (k + 1)
    gamma_c = 0.5 * np.eye(moving)                   # Gamma_C / tau^2 = sum Z_k / ((k + 1)(k + 2))
    product = np.empty((moving, moving))             # C Z_{k-1}
    k = 0
    bound = 1.0
    while bound > ROUND_OFF:
        k += 1
        # Z_k = (t/k) C Z_{k-1} and the three sums, in place, without the four small arrays
        # a term that matmul and the expressions made (3 us of the 7.5 of this function)
        scale = tau / k
        psi_weight = 1.0 / (k + 1)                   # (a product: 2 x 81 divisions a term cost 1 us)
        gamma_weight = 1.0 / ((k + 1) * (k + 2))
        product.fill(0.0)
        add_product(product, c, term)
        for i in range(moving):
            for j in range(moving):
                value = scale * product[i, j]
                term[i, j] = value
                phi_c[i, j] += value
                psi_c[i, j] += psi_weight * value
                gamma_c[i, j] += gamma_weight * value
        bound *= norm / (k + 1)
    b_psi = tau * matmul(b, psi_c)                   # B Psi_C
    b_gamma = (tau * tau) * matmul(b, gamma_c)       # B Gamma_C
    phi_11[:6, :6] = phi_c[:6, :6]
    phi_11[:6, 9:] = phi_c[:6, 6:]
    phi_11[9:, :6] = phi_c[6:, :6]
    phi_11[9:, 9:] = phi_c[6:, 6:]
    phi_11[6:9, :6] = b_psi[:, :6]
    phi_11[6:9, 9:] = b_psi[:, 6:]
    psi[:6, :6] = tau * psi_c[:6, :6]
    psi[:6, 9:] = tau * psi_c[:6, 6:]
    psi[9:, :6] = tau * psi_c[6:, :6]
    psi[9:, 9:] = tau * psi_c[6:, 6:]
    psi[6:9, :6] = b_gamma[:, :6]
    psi[6:9, 9:] = b_gamma[:, 6:]
    for i in range(positions):
        phi_11[6 + i, 6 + i] = 1.0
        psi[6 + i, 6 + i] = tau
    for _ in range(squarings):                       # e^{2A t} = e^{At}^2, Psi(2t) = Psi(t) (I + e^{At})
        psi = psi + matmul(psi, phi_11)
        phi_11 = matmul(phi_11, phi_11)
    a_12 = np.ascontiguousarray(a[:rows, rows:])
    phi_12_t = matmul(transposed(a_12), transposed(psi))   # (Psi A_12)' = A_12' Psi' (A_12' sparse:
    top = np.empty((rows, n))                              # the kinematic rows of A_12 are 0)
    top[:, :rows] = phi_11
    top[:, rows:] = transposed(phi_12_t)
    return top


def covariance_flow(a, p, q, h):
    """P(h) of P_dot = A P + P A' + Q with A and Q held over the step (paper eq 37
    without its measurement term): P(h) = Phi P Phi' + Q_d with Phi = e^{A h} and
    Q_d = int_0^h e^{As} Q e^{A's} ds (Van Loan, IEEE TAC 23(3), 1978).

    Phi is exact to round-off (:func:`transition_top`).  Q_d by the trapezoidal rule,
    (h/2) (Phi Q Phi' + Q), folded into the one product Phi (P + h/2 Q) Phi' + h/2 Q:
    exact to second order in h, its error (h^3/12) (A^2 Q + 2 A Q A' + Q A'^2) + O(h^4)
    is relative (||A|| h)^2 / 3 (5e-4 at the 10 ms step, ||A h||_1 = 0.04), far inside
    the uncertainty of the densities Q; a sum of positive semi-definite terms, it keeps
    P symmetric positive definite for any step.  With Phi = [[T], [0 I]] (T its 12 top
    rows), Phi S Phi' = [[T S T', (T S)_2], [(T S)_2', S_22]]: 12 n^2 + 12^2 n
    multiply-adds instead of 2 n^3 (fewer: the products skip T's zeros).  The result is
    symmetrised, (X + X')/2, in the one pass that assembles it."""
    n = p.shape[0]
    top = transition_top(a, h)
    half = 0.5 * h
    start = np.empty((n, n))                         # S = P + h/2 Q (a plain array: an expression
    start[:] = p + half * q                          # indexed by a pair does not compile)
    left = matmul(top, start)                        # T S, 12 x n
    corner = matmul(top, transposed(left))           # T (T S)' = (T S T')'
    out = np.empty((n, n))
    for i in range(n):
        for j in range(i, n):
            if j < VEHICLE:
                value = 0.5 * ((corner[j, i] + half * q[i, j]) + (corner[i, j] + half * q[j, i]))
            elif i < VEHICLE:
                value = 0.5 * ((left[i, j] + half * q[i, j]) + (left[i, j] + half * q[j, i]))
            else:
                value = 0.5 * ((start[i, j] + half * q[i, j]) + (start[j, i] + half * q[j, i]))
            out[i, j] = value
            out[j, i] = value
    return out


def consider_flow(a, sensitivity, drag_rate, consider_dof, h):
    """S(h) of S' = A S - df/dtheta_c over the step, A held, to second order in h:
    S + h (A (S + (h/2) (A S - F)) - F) = S + h A (S + (h/2) A S) - h (F + (h/2) A F),
    F = df/dtheta_c, whose column j is the drag term of f at DOF consider_dof[j]
    (:func:`drag_accelerations`, ``drag_rate``) and 0 elsewhere (Bierman 1977, ch. VIII;
    fmus/estimator/adaptive_kalman.py)."""
    k = sensitivity.shape[1]
    rate = matmul(a, sensitivity)                    # A S
    for j in range(k):
        rate[consider_dof[j], j] -= drag_rate[consider_dof[j]]
    stage = np.empty_like(sensitivity)               # (plain arrays: an expression indexed by
    stage[:] = sensitivity + (0.5 * h) * rate        # a pair does not compile)
    out = np.empty_like(sensitivity)                 # S + (h/2) (A S - F)
    out[:] = sensitivity + h * matmul(a, stage)
    for j in range(k):
        out[consider_dof[j], j] -= h * drag_rate[consider_dof[j]]
    return out


#pythran export update(float[:], float[:,:] order(C), float[:], int[:], int[:], float[:], int[:], float[:], float[:,:] order(C))
def update(x, p, z, state_index, bias_index, variance, wrap, gain_mask, sensitivity):
    """Flow 2: the measurement update with the samples z (one row each), exactly
    over the step with z held, in Joseph form (paper eqs 36-38 as in
    fmus/estimator/kalman.py):

        h_i(x) = x[state_index_i] (+ x[bias_index_i] if >= 0), linear, so H is exact;
        S = H P H' + R,  K = P H' S^-1, then the rows of K of the consider states
        zeroed (gain_mask 0: Schmidt-Kalman), x+ = x + K (z - h(x)),
        P+ = (I - K H) P (I - K H)' + K R K'   (exact for any K, so also the masked one).

    The Joseph form is evaluated expanded, P - K U' - U K' + K S K' (U = P H'), which is
    the same polynomial in K, so exact for any K too: symmetrised, it is
    P - (K Z' + Z K') / 2 with Z = 2 U - K S, one n x m x n product (the textbook
    form takes three).  ``wrap`` marks the angle residuals (wrapped to [-pi, pi)).
    The consider sensitivity (n x k, k >= 0) takes the filter's own unmasked gain,
    S+ = S - U S^-1 H S (Bierman 1977, ch. VIII), solved with the gain.  Returns x+,
    P+, the normalised innovation squared r' S^-1 r and S+."""
    n = x.shape[0]
    m = z.shape[0]
    k = sensitivity.shape[1]
    residual = np.empty(m)
    p_ht = np.empty((n, m))                                   # U = P H'
    for j in range(m):
        state = state_index[j]
        bias = bias_index[j]
        predicted = x[state]
        for i in range(n):
            p_ht[i, j] = p[i, state]
        if bias >= 0:
            predicted += x[bias]
            for i in range(n):
                p_ht[i, j] += p[i, bias]
        residual[j] = z[j] - predicted
        if wrap[j]:
            residual[j] = wrap_angle(residual[j])
    innovation = np.empty((m, m))                             # S = H P H' + R
    for i in range(m):
        for j in range(m):
            innovation[i, j] = p_ht[state_index[i], j]
            if bias_index[i] >= 0:
                innovation[i, j] += p_ht[bias_index[i], j]
        innovation[i, i] += variance[i]
    for i in range(m):
        for j in range(i + 1, m):
            mean = 0.5 * (innovation[i, j] + innovation[j, i])
            innovation[i, j] = mean
            innovation[j, i] = mean
    right = np.empty((m, n + 1 + k))                          # [H P | r | H S], one solve for all
    for j in range(m):
        for i in range(n):
            right[j, i] = p_ht[i, j]
        right[j, n] = residual[j]
        for c in range(k):
            right[j, n + 1 + c] = sensitivity[state_index[j], c]
            if bias_index[j] >= 0:
                right[j, n + 1 + c] += sensitivity[bias_index[j], c]
    solved = solve_spd(innovation, right)
    nis = 0.0
    for j in range(m):
        nis += residual[j] * solved[j, n]
    gain = np.empty((n, m))                                   # P H' S^-1, consider rows zero
    for i in range(n):
        for j in range(m):
            gain[i, j] = solved[j, i] * gain_mask[i]
    new_x = x.copy()
    for i in range(n):
        for j in range(m):
            new_x[i] += gain[i, j] * residual[j]
    new_x[ROLL] = wrap_angle(new_x[ROLL])
    new_x[YAW] = wrap_angle(new_x[YAW])
    z_matrix = np.empty((n, m))                               # Z = 2 U - K S
    z_matrix[:] = 2.0 * p_ht - matmul(gain, innovation)
    product = matmul(gain, transposed(z_matrix))              # K Z'
    out = np.empty((n, n))
    for i in range(n):
        for j in range(i, n):
            value = 0.5 * ((p[i, j] - product[i, j]) + (p[j, i] - product[j, i]))
            out[i, j] = value
            out[j, i] = value
    new_sensitivity = sensitivity.copy()
    for i in range(n):
        for c in range(k):
            for j in range(m):
                new_sensitivity[i, c] -= p_ht[i, j] * solved[j, n + 1 + c]
    return new_x, out, nis, new_sensitivity


def thrust_and_noise(forces, thrust, h, allocation, thrust_max, lag, x, rigid, added_nominal, added_map,
                     q_diagonal, thrust_uncertainty, thrust_error_time):
    """tau = B f (paper eqs 12-15) of the saturated commands (eq 15: +-thrust_max), through
    the nominal first-order thruster lag if lag > 0 (exact step average for a held
    command), and G Q G' = diag(q) plus, if thrust_uncertainty > 0, the actuator noise
    M^-1 B diag((k f)^2 T_f) B' M^-1 on the accelerations (M with the estimated added
    mass).  Returns tau, the lag's state at the end of the step, and G Q G'."""
    n = x.shape[0]
    applied = np.empty(6)
    for i in range(6):
        applied[i] = min(max(forces[i], -thrust_max), thrust_max)
    effective = applied.copy()
    new_thrust = applied.copy()
    if lag > 0.0:
        decay = math.exp(-h / lag)
        for i in range(6):
            effective[i] = applied[i] + (thrust[i] - applied[i]) * (lag / h) * (1.0 - decay)
            new_thrust[i] = applied[i] + (thrust[i] - applied[i]) * decay
    tau = np.zeros(6)
    for i in range(6):
        for j in range(6):
            tau[i] += allocation[i, j] * effective[j]
    q = np.zeros((n, n))
    for i in range(n):
        q[i, i] = q_diagonal[i]
    if thrust_uncertainty > 0.0:
        added = scaled_coefficients(x, added_nominal, added_map)
        g = np.empty((6, 6))
        for i in range(6):
            for j in range(6):
                g[i, j] = allocation[i, j] / (rigid[i] + added[i])
        for j in range(6):
            density = (thrust_uncertainty * applied[j]) ** 2 * thrust_error_time
            for i in range(6):
                for k in range(6):
                    q[i, k] += g[i, j] * density * g[k, j]
    return tau, new_thrust, q


#pythran export predict(float[:], float[:,:] order(C), float[:], float[:], float, float[:], float[:], float[:], float[:,:] order(C), float[:,:] order(C), int, int[:], int[:], int, float[:,:] order(C), float, float, float[:], float, float, float[:,:] order(C), int[:])
def predict(x, p, forces, thrust, h, rigid, added_nominal, drag_nominal, drag_map, added_map,
            i_current, force_dof, force_state, coriolis, allocation, thrust_max, lag, q_diagonal,
            thrust_uncertainty, thrust_error_time, sensitivity, consider_dof):
    """Flow 1 (paper eqs 36-37 without their measurement terms), in one call: tau, the
    lag and G Q G' (:func:`thrust_and_noise`), one classical RK4 step of the mean,
    :func:`covariance_flow` with A (:func:`jacobian`) held at x(t), and the consider
    sensitivity (:func:`consider_flow`; n x 0 without consider parameters).  Returns x,
    P, the lag's state and S.  (The FMU calls :func:`step`, which runs this, then update
    and outputs.)"""
    tau, new_thrust, q = thrust_and_noise(forces, thrust, h, allocation, thrust_max, lag, x, rigid,
                                          added_nominal, added_map, q_diagonal, thrust_uncertainty,
                                          thrust_error_time)
    k1, a = jacobian(x, tau, rigid, added_nominal, drag_nominal, drag_map, added_map,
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
    rows = x[:VEHICLE].shape[0]                     # (a bound from a shape: transition_top)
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
