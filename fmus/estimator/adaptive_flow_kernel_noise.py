"""Kernel part: the adaptive EKF's thrust and process-noise model.

Part of adaptive_flow_kernel.py, compiled into its twin (no exports of its own): the
forces the commands give through the nominal thruster lag, and the process noise G Q G'
with the thrust-proportional actuator noise (adaptive_kalman.py, design choice 3).
"""
import math

import numpy as np

from .adaptive_flow_kernel_model import scaled_coefficients


def thrust_and_noise(forces, thrust, h, allocation, thrust_max, lag, x, rigid, added_nominal, added_map,
                     q_diagonal, thrust_uncertainty, thrust_error_time):
    """tau = B f (paper eqs 12-15) of the saturated commands (eq 15: +-thrust_max), through
    the nominal first-order thruster lag if lag > 0 (exact step average for a held
    command), and G Q G' = diag(q) plus, if thrust_uncertainty > 0, the actuator noise
    M^-1 B diag(2 (k f)^2 T_f) B' M^-1 on the accelerations (M with the estimated added
    mass).  Returns tau, the lag's state at the end of the step, and G Q G'.

    The actuator noise: each motor's thrust error is a first-order Gauss-Markov process of
    variance (k f)^2 and time constant T_f, e_dot = -e / T_f + w.  Its power spectral
    density is S(omega) = 2 sigma^2 T_f / (1 + (omega T_f)^2) (two-sided, with
    int S d omega / 2 pi = sigma^2); over times long against T_f it acts as white noise
    of density S(0) = 2 sigma^2 T_f, the density a white-noise model must be given
    (Brown and Hwang, Introduction to Random Signals and Applied Kalman Filtering, 4th
    ed., 2012, ch. 2, the first-order Gauss-Markov process).  Hence the factor 2."""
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
            density = 2.0 * (thrust_uncertainty * applied[j]) ** 2 * thrust_error_time
            for i in range(6):
                for k in range(6):
                    q[i, k] += g[i, j] * density * g[k, j]
    return tau, new_thrust, q
