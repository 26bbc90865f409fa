"""Kernel part: the EKF's prediction, flow 1 of eqs 36-37 (fmus/estimator/kalman.py).

Part of kalman_flow_kernel.py, compiled into its twin (no exports of its own).  One RK4
step for the state, and the exact linear flow of the covariance equation with A (eq 39)
held: :func:`lyapunov_flow_into`, the Taylor series of that flow, every term summed in
place and every product skipping A's zeros (:func:`nonzero_rows`).  Interpreted,
fmus/estimator/kalman.py puts numpy's one-call equivalents in place of the written-out
helpers here (the same operations).
"""
import math

import numpy as np

from ..common.rigid_body_kernel import rk4_steps, state_jacobian
from .filter_kernel_loops import symmetric_part_into

#: Largest ||L||_1 tau of one sub-step of :func:`lyapunov_flow_into`: the series
#: then converges at least like 2^-k / k!, without cancellation.
SERIES_RADIUS = 0.5
ROUND_OFF = 2.220446049250313e-16     # np.finfo(float).eps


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
    filter_kernel_loops.product_into, hence its result, bit for bit."""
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


def predict_into(state, covariance, tau, h, drag, inverse_mass, added_mass, current_ned, process,
                 flowed, product, term, total, predicted):
    """Flow 1: eq 36 and eq 37 without their measurement terms, A (eq 39) held
    at x^(t): one RK4 step for the state (returned), the exact linear flow for P
    (into ``predicted``; ``flowed``, ``product``, ``term`` and ``total`` are scratch).
    Nothing is written before both have been computed."""
    a = state_jacobian(state, drag, inverse_mass)
    new_state = rk4_steps(state, tau, h, 1, drag, inverse_mass, added_mass, current_ned)
    flowed[:, :] = covariance
    lyapunov_flow_into(a, flowed, process, h, product, term, total)
    symmetric_part_into(flowed, predicted)
    return new_state
