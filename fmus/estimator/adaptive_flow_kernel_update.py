"""Kernel part: the adaptive EKF's measurement update, flow 2, in Joseph form.

Part of adaptive_flow_kernel.py, compiled into its twin (no exports of its own; the
kernel exports it as ``update``).  The measurements are linear (a state, plus a bias
state for the gyros and the compass), so H is exact.
"""
import numpy as np

from ..common.rigid_body_kernel import wrap_angle
from .adaptive_flow_kernel_model import ROLL, YAW
from .filter_kernel_loops import matmul, solve_spd, transposed


def joseph_update(x, p, z, state_index, bias_index, variance, wrap, gain_mask, sensitivity):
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
