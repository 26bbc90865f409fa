"""Kernel part: the EKF's measurement update, flow 2 of eqs 36-38 (fmus/estimator/kalman.py).

Part of kalman_flow_kernel.py, compiled into its twin (no exports of its own): the
update with z held over the step, solved exactly, in Joseph form, every array made once
and written in place.
"""
import numpy as np

from ..common.rigid_body_kernel import wrap_angle
from .filter_kernel_loops import identity_into, product_into, solve_spd, symmetric_part_into, transpose_into

ROLL = 9                              # indices of roll and yaw in the state (eq 2)
YAW = 11


def correct_into(state, covariance, measurement, variance, measured, angles, joseph, joseph_p,
                 joseph_p_t, corrected_t, noise_t, new_state, new_covariance):
    """Flow 2: the measurement terms of eqs 36-38, solved exactly over the step
    with z held: the discrete update with the sensor variances R/h, in Joseph form,

        K = P H' (H P H' + R/h)^-1,  x^+ = x^ + K (z - H x^),
        P+ = (I - K H) P (I - K H)' + K (R/h) K',

    into ``new_state`` and ``new_covariance``; ``joseph`` (I - K H), ``joseph_p``
    ((I - K H) P), ``joseph_p_t`` (its transpose), ``corrected_t`` (P+ transposed, before
    it is made symmetric) and ``noise_t`` ((K R/h K')') are n x n scratch.  H (eq 39)
    selects the states ``measured``, so H x^, H P H' and P H' are picked out of x^ and P;
    ``angles`` are the measurements whose residuals wrap.

    P+ is computed transposed, (P+)' = (I - K H) ((I - K H) P)' + (K R/h) K', so that
    both products have I - K H or K on the left and skip its zeros
    (filter_kernel_loops.product_into): I - K H is the identity in its unmeasured columns.
    Each entry is the same products, commuted, summed in the same order as in P+ itself,
    and (P + P') / 2 is the same for a matrix and its transpose: the result is the same to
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
    identity_into(joseph)
    gain = np.empty((n, m))                                     # K
    transpose_into(gain_t, gain)
    weighted_t = np.empty((m, n))                               # (K R/h)'
    for j in range(m):
        for i in range(n):
            joseph[i, measured[j]] -= gain_t[j, i]
            weighted_t[j, i] = gain_t[j, i] * variance[j]
    product_into(joseph, covariance, joseph_p)                       # (I - K H) P
    transpose_into(joseph_p, joseph_p_t)
    product_into(joseph, joseph_p_t, corrected_t)                    # ((I - K H) P (I - K H)')'
    product_into(gain, weighted_t, noise_t)                          # K (K R/h)' = (K R/h K')'
    corrected_t += noise_t
    symmetric_part_into(corrected_t, new_covariance)
