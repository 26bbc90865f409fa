"""Kernel: one step of the continuous EKF of eqs 36-39, split into its two exact flows.

See fmus/estimator/kalman.py for why the step is split (Lie-Trotter) and
fmus/common/rigid_body_kernel.py for what a kernel module is: plain numpy that
Pythran compiles ahead of time.  Products of matrices are written as
loops (:func:`product_into`) because the compiled twin is built without
a BLAS library, which keeps the FMU free of native dependencies; the
innovation system is solved by :func:`solve_spd` for the same reason.  Every
array of a step is made once and written in place: Pythran allocates each
temporary of an expression, and at 12 x 12 these cost more than the arithmetic.
The FMU's call, :func:`filter_step_into`, makes none of its 12 x 12 matrices:
they are the slots of a workspace that the caller keeps (:func:`workspace`),
and the step's result is written into the caller's state and covariance.
Interpreted, the loops would be slow, so fmus/estimator/kalman.py puts numpy's
one-call equivalents in place of the helpers (the same operations).
"""
import math

import numpy as np

from ..common.rigid_body_kernel import finite_length, rk4_steps, state_jacobian, wrap_angle

#: Largest ||L||_1 tau of one sub-step of :func:`lyapunov_flow_into`: the series
#: then converges at least like 2^-k / k!, without cancellation.
SERIES_RADIUS = 0.5
ROUND_OFF = 2.220446049250313e-16     # np.finfo(float).eps
ROLL = 9                              # indices of roll and yaw in the state (eq 2)
YAW = 11
#: The slots of :func:`workspace`, n x n each.  The prediction uses the first five
#: (P flowed, A T, the term T_k, the series' sum, and the predicted P); the correction
#: reads the predicted P and reuses the other slots.
FLOWED = 0
PRODUCT = 1
TERM = 2
TOTAL = 3
PREDICTED = 4
NOISE = 5
SLOTS = 6
JOSEPH = FLOWED                       # I - K H
JOSEPH_P = PRODUCT                    # (I - K H) P
JOSEPH_P_T = TERM                     # its transpose
CORRECTED_T = TOTAL                   # P+ transposed, before it is made symmetric


def product_into(a, b, out):
    """out = a @ b, as the sum over k of a[i, k] b[k, j], k ascending, for C-contiguous a and b.

    Written out because the compiled twin is built without BLAS; interpreted,
    fmus/estimator/kalman.py puts numpy's matmul in its place (same product,
    one call).  The operands must be contiguous: Pythran 0.19 computes
    garbage when a transposed view enters a broadcast expression (found by
    tests/unit/test_kernel_equivalence.py).

    A zero a[i, k] is skipped: the Jacobian A of eq 39 has 35 nonzeros of 144
    and I - K H of :func:`correct_into` has its unmeasured columns of the identity.
    Skipping changes no bit when b is finite: a product 0 * b[k, j] is +-0, and
    a sum that starts at +0 (and so is never -0) is unchanged by adding +-0 in
    IEEE 754 arithmetic.  (An infinite b[k, j] times a zero a[i, k] would have
    given NaN; skipped, the result stays infinite, which is non-finite alike.)
    """
    for i in range(a.shape[0]):
        for j in range(b.shape[1]):
            out[i, j] = 0.0
        for k in range(a.shape[1]):
            a_ik = a[i, k]
            if a_ik != 0.0:
                for j in range(b.shape[1]):
                    out[i, j] += a_ik * b[k, j]


def nonzero_rows(a):
    """The nonzero entries of a, row by row with k ascending: (row starts, columns, values),
    so that :func:`sparse_product_into` repeats no test of a zero (A of eq 39 enters ten
    products a step).  Counted first, so that the lists are as long as A has nonzeros (35 of
    144: small blocks, which the allocator serves from its cache).  Interpreted, kalman.py
    makes this a itself (numpy's product is dense)."""
    rows = a.shape[0]
    count = 0
    for i in range(rows):
        for k in range(a.shape[1]):
            if a[i, k] != 0.0:
                count += 1
    starts = np.zeros(rows + 1, dtype=np.int64)
    columns = np.zeros(count, dtype=np.int64)
    values = np.zeros(count)
    count = 0
    for i in range(rows):
        starts[i] = count
        for k in range(a.shape[1]):
            if a[i, k] != 0.0:
                columns[count] = k
                values[count] = a[i, k]
                count += 1
    starts[rows] = count
    return starts, columns, values


def sparse_product_into(rows, b, out):
    """out = a @ b for a given as :func:`nonzero_rows`: the sums and their order of
    :func:`product_into`, hence its result, bit for bit."""
    starts, columns, values = rows
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            out[i, j] = 0.0
        for e in range(starts[i], starts[i + 1]):
            a_ik = values[e]
            k = columns[e]
            for j in range(out.shape[1]):
                out[i, j] += a_ik * b[k, j]


def first_term_into(product, q, tau, flowed, term, total):
    """T_1 = tau (A P + (A P)' + Q) of :func:`lyapunov_flow_into` into term, and total = P + T_1
    (``product`` = A P); elementwise, in the order of that expression."""
    for i in range(term.shape[0]):
        for j in range(term.shape[1]):
            t = tau * (product[i, j] + product[j, i] + q[i, j])
            term[i, j] = t
            total[i, j] = flowed[i, j] + t


def next_term_into(product, scale, term, total):
    """T_k = scale (A T + (A T)') of :func:`lyapunov_flow_into` into term, added to total
    (``product`` = A T_{k-1}, ``scale`` = tau / k).  T_k is symmetric to the bit (an
    entry and its mirror are the same two numbers added, and IEEE addition commutes),
    so each pair is computed once."""
    for i in range(term.shape[0]):
        for j in range(i, term.shape[1]):
            t = scale * (product[i, j] + product[j, i])
            term[i, j] = t
            total[i, j] += t
            if j != i:
                term[j, i] = t
                total[j, i] += t


def symmetric_part_into(p, out):
    """out = (P + P') / 2: the covariance kept exactly symmetric after each flow."""
    for i in range(p.shape[0]):
        for j in range(p.shape[1]):
            out[i, j] = 0.5 * (p[i, j] + p[j, i])


def transpose_into(a, out):
    """out = a'."""
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            out[j, i] = a[i, j]


def identity_into(out):
    """out = I."""
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            out[i, j] = 0.0
        out[i, i] = 1.0


def solve_spd(s, b):
    """s^-1 b for a symmetric positive definite s, by Gauss-Jordan elimination
    (interpreted, kalman.py puts numpy's LAPACK solver in its place).

    Without pivoting: elimination on a symmetric positive definite matrix is
    stable without it (Golub and Van Loan, Matrix Computations, 4th ed., 4.2).
    Written out in place, with no temporary array: step k divides row k by the
    pivot and subtracts a[i, k] times it from every other row, in b and in the
    columns of s after k (s's other columns are never read again).
    """
    a = s.copy()
    x = b.copy()
    n = a.shape[0]
    for k in range(n):
        pivot = a[k, k]
        for j in range(k + 1, n):
            a[k, j] = a[k, j] / pivot
        for j in range(x.shape[1]):
            x[k, j] = x[k, j] / pivot
        for i in range(n):
            if i != k:
                factor = a[i, k]
                for j in range(k + 1, n):
                    a[i, j] -= factor * a[k, j]
                for j in range(x.shape[1]):
                    x[i, j] -= factor * x[k, j]
    return x


#pythran export workspace(int)
def workspace(n):
    """The scratch matrices of a filter step for n states, :data:`SLOTS` of n x n, made once by
    the caller and passed to every :func:`filter_step_into`.  Separate matrices rather than one
    3-D array: a slot of one is a view, which Pythran compiles into slower loops."""
    return (np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)),
            np.zeros((n, n)))


#pythran export lyapunov_flow(float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), float)
def lyapunov_flow(a, p, q, h):
    """P(h) of :func:`lyapunov_flow_into`, as a new matrix (P is left as it is)."""
    work = workspace(p.shape[0])
    flowed = work[FLOWED]
    flowed[:, :] = p
    lyapunov_flow_into(a, flowed, q, h, work[PRODUCT], work[TERM], work[TOTAL])
    return flowed.copy()


def lyapunov_flow_into(a, flowed, q, h, product, term, total):
    """P(h) for P_dot = L(P) + Q, L(X) = A X + X A', with A and Q constant (eq 37
    without its measurement term), exact up to round-off: ``flowed`` holds P on entry
    and P(h) on return; ``product``, ``term`` and ``total`` are its scratch.

    The equation is linear with constant coefficients, so P(t) is analytic
    and its Taylor series converges for every t:
        P(tau) = sum_k T_k,  T_0 = P,  T_1 = tau (L(P) + Q),  T_{k+1} = tau / (k+1) L(T_k),
    which is e^{A tau} P e^{A' tau} plus Van Loan's discrete process noise
    int_0^tau e^{A s} Q e^{A' s} ds (IEEE TAC 23(3), 1978); RK4 is this
    series cut after T_4.  With ||L||_1 <= ||A||_1 + ||A'||_1 <= 2 max(||A||_1,
    ||A||_inf) (A' on the right of X brings in A's row sums), the step h is split
    into n sub-steps with theta = ||L||_1 tau <= 1/2, and the series is cut
    after the last T_k whose successor's bound, ||T_{k+1}|| <= theta^(k+1) /
    (k+1)! ||P + tau Q||, is below round-off.  The terms are symmetric (L maps
    symmetric matrices to symmetric ones), so L(T) = A T + (A T)'.  The products
    skip A's zeros (:func:`nonzero_rows`), and every term is summed in place.
    """
    column_sums = np.sum(np.abs(a), axis=0)
    if not np.isfinite(np.sum(column_sums)):      # (a max would skip a NaN when compiled)
        raise FloatingPointError("the Jacobian A of eq 39 is not finite: the estimate has diverged")
    norm = 2.0 * max(np.max(column_sums), np.max(np.sum(np.abs(a), axis=1)))
    substeps = max(1, int(math.ceil(norm * h / SERIES_RADIUS)))
    tau = h / substeps
    theta = norm * tau
    terms, next_bound = 1, theta ** 2 / 2.0        # ||T_{k+1}|| / ||P|| <= theta^(k+1) / (k+1)!
    while next_bound > ROUND_OFF:
        terms += 1
        next_bound *= theta / (terms + 1)
    a_rows = nonzero_rows(a)
    for _ in range(substeps):
        sparse_product_into(a_rows, flowed, product)
        first_term_into(product, q, tau, flowed, term, total)          # T_1
        for k in range(2, terms + 1):
            sparse_product_into(a_rows, term, product)
            next_term_into(product, tau / k, term, total)              # T_k = tau / k L(T_{k-1})
        flowed[:, :] = total


def predict_into(state, covariance, tau, h, drag, inverse_mass, added_mass, current_ned, process, work):
    """Flow 1: eq 36 and eq 37 without their measurement terms, A (eq 39) held
    at x^(t): one RK4 step for the state (returned), the exact linear flow for P
    (into work[PREDICTED]).  Nothing is written before both have been computed."""
    a = state_jacobian(state, drag, inverse_mass)
    new_state = rk4_steps(state, tau, h, 1, drag, inverse_mass, added_mass, current_ned)
    flowed = work[FLOWED]
    flowed[:, :] = covariance
    lyapunov_flow_into(a, flowed, process, h, work[PRODUCT], work[TERM], work[TOTAL])
    symmetric_part_into(flowed, work[PREDICTED])
    return new_state


#pythran export predict(float[:], float[:,:] order(C), float[:], float, float[:], float[:], float[:], float[:], float[:,:] order(C))
def predict(state, covariance, tau, h, drag, inverse_mass, added_mass, current_ned, process):
    """:func:`predict_into`, returning (x^, P) predicted."""
    work = workspace(state.shape[0])
    new_state = predict_into(state, covariance, tau, h, drag, inverse_mass, added_mass, current_ned,
                             process, work)
    return new_state, work[PREDICTED].copy()


def correct_into(state, covariance, measurement, variance, measured, angles, work, new_state,
                 new_covariance):
    """Flow 2: the measurement terms of eqs 36-38, solved exactly over the step
    with z held: the discrete update with the sensor variances R/h, in Joseph form,

        K = P H' (H P H' + R/h)^-1,  x^+ = x^ + K (z - H x^),
        P+ = (I - K H) P (I - K H)' + K (R/h) K',

    into ``new_state`` and ``new_covariance`` (``covariance`` is work[PREDICTED]).
    H (eq 39) selects the states ``measured``, so H x^, H P H' and P H' are
    picked out of x^ and P; ``angles`` are the measurements whose residuals wrap.

    P+ is computed transposed, (P+)' = (I - K H) ((I - K H) P)' + (K R/h) K', so that
    both products have I - K H or K on the left and skip its zeros
    (:func:`product_into`): I - K H is the identity in its unmeasured columns.  Each
    entry is the same products, commuted, summed in the same order as in P+ itself, and
    (P + P') / 2 is the same for a matrix and its transpose: the result is the same to
    the bit, at 1200 multiply-adds for the second product instead of 1728.
    """
    n = state.shape[0]
    m = measured.shape[0]
    residual = np.empty(m)
    h_p = np.empty((m, n))                                      # (P H')'
    innovation = np.empty((m, m))                               # H P H' + R/h
    for j in range(m):
        residual[j] = measurement[j] - state[measured[j]]       # z - H x^
        for i in range(n):
            h_p[j, i] = covariance[i, measured[j]]
        for i in range(m):
            innovation[i, j] = covariance[measured[i], measured[j]]
        innovation[j, j] += variance[j]
    for j in angles:
        residual[j] = wrap_angle(residual[j])
    gain_t = solve_spd(innovation, h_p)                         # K' = (H P H' + R/h)^-1 H P'
    for i in range(n):
        correction = 0.0
        for j in range(m):
            correction += gain_t[j, i] * residual[j]
        new_state[i] = state[i] + correction
    new_state[ROLL] = wrap_angle(new_state[ROLL])
    new_state[YAW] = wrap_angle(new_state[YAW])
    joseph = work[JOSEPH]
    identity_into(joseph)
    gain = np.empty((n, m))                                     # K
    transpose_into(gain_t, gain)
    weighted_t = np.empty((m, n))                               # (K R/h)'
    for j in range(m):
        for i in range(n):
            joseph[i, measured[j]] -= gain_t[j, i]
            weighted_t[j, i] = gain_t[j, i] * variance[j]
    joseph_p = work[JOSEPH_P]
    product_into(joseph, covariance, joseph_p)                       # (I - K H) P
    joseph_p_t = work[JOSEPH_P_T]
    transpose_into(joseph_p, joseph_p_t)
    corrected_t = work[CORRECTED_T]
    product_into(joseph, joseph_p_t, corrected_t)                    # ((I - K H) P (I - K H)')'
    noise_t = work[NOISE]
    product_into(gain, weighted_t, noise_t)                          # K (K R/h)' = (K R/h K')'
    corrected_t += noise_t
    symmetric_part_into(corrected_t, new_covariance)


#pythran export correct(float[:], float[:,:] order(C), float[:], float[:], int[:], int[:])
def correct(state, covariance, measurement, variance, measured, angles):
    """:func:`correct_into`, returning (x^, P) corrected."""
    n = state.shape[0]
    work = workspace(n)
    predicted = work[PREDICTED]
    predicted[:, :] = covariance
    new_state = np.empty(n)
    new_covariance = np.empty((n, n))
    correct_into(state, predicted, measurement, variance, measured, angles, work, new_state,
                 new_covariance)
    return new_state, new_covariance


def step_into(state, covariance, tau, h, measurement, drag, inverse_mass, added_mass, current_ned,
              process, variance, measured, angles, work):
    """One filter step of size h: :func:`predict_into`, then :func:`correct_into` (the
    Lie-Trotter split of eqs 36-37, kalman.py), x^ and P replaced by the result in place."""
    predicted = predict_into(state, covariance, tau, h, drag, inverse_mass, added_mass, current_ned,
                             process, work)
    correct_into(predicted, work[PREDICTED], measurement, variance, measured, angles, work, state,
                 covariance)


#pythran export step(float[:], float[:,:] order(C), float[:], float, float[:], float[:], float[:], float[:], float[:], float[:,:] order(C), float[:], int[:], int[:])
def step(state, covariance, tau, h, measurement, drag, inverse_mass, added_mass, current_ned, process,
         variance, measured, angles):
    """:func:`step_into`, returning (x^, P) after the step (the arguments are left as they are)."""
    new_state = state.copy()
    new_covariance = covariance.copy()
    step_into(new_state, new_covariance, tau, h, measurement, drag, inverse_mass, added_mass,
              current_ned, process, variance, measured, angles, workspace(state.shape[0]))
    return new_state, new_covariance


#pythran export filter_step_into(float[:], float[:,:] order(C), float list, float, float, float[:,:] order(C), float[:], float[:], float[:], float[:], float[:,:] order(C), float[:], int[:], int[:], (float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), float[:,:] order(C)))
def filter_step_into(state, covariance, inputs, h, thrust_max, allocation, drag, inverse_mass,
                     added_mass, current_ned, process, variance, measured, angles, work):
    """:func:`step_into` from the estimator FMU's inputs as they arrive, ``inputs`` = [z (the
    measurements), f (the six motor commands)] as the list the FMU holds them in (no numpy
    array made in Python): f is clipped to +-thrust_max and mapped to tau = B f (eq 12)
    here, so that a step costs one call from Python.  ``state`` and ``covariance`` are
    replaced by the step's result, ``work`` is :func:`workspace`'s, and the FMU's outputs,
    [x^, diag(P)], are returned as a list.  A non-finite input is refused with ValueError
    before anything is computed (finite_length): the FMU leaves that check to this call
    (SubjugatorSlave.kernel_checks_real_inputs) and then names the input."""
    m = measured.shape[0]
    motors = finite_length(inputs) - m           # (bounds from shapes: the loops stay loops)
    measurement = np.empty(m)
    for j in range(m):
        measurement[j] = inputs[j]
    applied = np.empty(motors)
    for i in range(motors):
        applied[i] = min(max(inputs[m + i], -thrust_max), thrust_max)
    tau = np.empty(allocation.shape[0])
    for i in range(allocation.shape[0]):
        total = 0.0
        for j in range(motors):
            total += allocation[i, j] * applied[j]
        tau[i] = total
    step_into(state, covariance, tau, h, measurement, drag, inverse_mass, added_mass, current_ned,
              process, variance, measured, angles, work)
    n = state.shape[0]
    outputs = [0.0] * (2 * n)
    for i in range(n):
        outputs[i] = float(state[i])                # (Python floats when interpreted too)
        outputs[n + i] = float(covariance[i, i])
    return outputs
