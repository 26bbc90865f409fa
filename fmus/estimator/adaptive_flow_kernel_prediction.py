"""Kernel part: the adaptive EKF's covariance prediction, flow 1 of eq 37 with A held.

Part of adaptive_flow_kernel.py, compiled into its twin (no exports of its own): the
transition Phi = e^{A h} exact to round-off (:func:`transition_top`), the structured Van
Loan flow of P (:func:`covariance_flow`) and the consider sensitivity
(:func:`consider_flow`).  The products are written for the structure of A
(docs/kernels.md, "No BLAS"): they skip zero entries of their left operand, and the
12 x 12 transition works on the 9 states whose columns of A are not zero (the positions
enter no rate).  The augmented states' rows of A are zero (constants and random walks)
but for the diagonal -decay_i of the Gauss-Markov states, which ``transition_top`` and
``covariance_flow`` rely on: Phi's augmented block is then diagonal, e^{-decay_i h}.
"""
import numpy as np

from .adaptive_flow_kernel_model import VEHICLE
from .filter_kernel_loops import add_product, matmul, transposed

ROUND_OFF = 2.220446049250313e-16     # np.finfo(float).eps


def transition_top(a, h, decay):
    """The top block rows [Phi_11, Phi_12] of Phi = e^{A h} for an A whose rows below 12
    are zero but for the diagonal -decay_i of Gauss-Markov states (``decay``, length n, 0
    for the vehicle states, constants and random walks):

        Phi = [[e^{A_11 h}, Psi A_12 E], [0, e^{-decay h}]],   Psi = int_0^h e^{A_11 s} ds,

    E = diag(1 - decay_i h / 2): int_0^h e^{A_11 (h - s)} a_i e^{-decay_i s} ds to second
    order in h (relative error (decay_i h)^2 / 6, 7e-6 for a 1.5 s Gauss-Markov at 10 ms);
    exact to round-off for the columns whose decay is 0.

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
    for j in range(rows, n):
        if decay[j] != 0.0:
            weight = 1.0 - 0.5 * h * decay[j]
            for i in range(rows):
                top[i, j] *= weight
    return top


def covariance_flow(a, p, q, h, decay):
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
    symmetrised, (X + X')/2, in the one pass that assembles it.  Gauss-Markov states
    (``decay``, :func:`transition_top`) make Phi's augmented block D = e^{-decay h}
    diagonal: (T S)_2 D and D S_22 D in place of (T S)_2 and S_22."""
    n = p.shape[0]
    top = transition_top(a, h, decay)
    keep = np.ones(n)                                # D, 1 for the constants and walks
    for i in range(VEHICLE, n):
        if decay[i] != 0.0:
            keep[i] = np.exp(-decay[i] * h)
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
                value = 0.5 * ((keep[j] * left[i, j] + half * q[i, j]) + (keep[j] * left[i, j] + half * q[j, i]))
            else:
                value = 0.5 * ((keep[i] * keep[j] * start[i, j] + half * q[i, j])
                               + (keep[i] * keep[j] * start[j, i] + half * q[j, i]))
            out[i, j] = value
            out[j, i] = value
    return out


def consider_flow(a, sensitivity, drag_rate, consider_dof, h):
    """S(h) of S' = A S - df/dtheta_c over the step, A held, to second order in h:
    S + h (A (S + (h/2) (A S - F)) - F) = S + h A (S + (h/2) A S) - h (F + (h/2) A F),
    F = df/dtheta_c, whose column j is the drag term of f at DOF consider_dof[j]
    (adaptive_flow_kernel_model.drag_accelerations, ``drag_rate``) and 0 elsewhere (Bierman 1977, ch. VIII;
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
