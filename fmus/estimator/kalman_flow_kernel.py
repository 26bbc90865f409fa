"""Kernel: one step of the continuous EKF of eqs 36-39, split into its two exact flows.

See fmus/estimator/kalman.py for why the step is split (Lie-Trotter) and
fmus/common/rigid_body_kernel.py for what a kernel module is: plain numpy that
Pythran compiles ahead of time.  This module holds the exported calls and the
workspace; the flows are its parts, compiled into its twin with it:
kalman_flow_kernel_prediction.py (flow 1, the exact Lyapunov flow of P) and
kalman_flow_kernel_update.py (flow 2, the Joseph update), on the written-out matrix
loops of filter_kernel_loops.py (the twin is built without a BLAS library, which keeps
the FMU free of native dependencies).  Every array of a step is made once and written
in place: Pythran allocates each temporary of an expression, and at 12 x 12 these cost
more than the arithmetic.  The FMU's call, :func:`filter_step_into`, makes none of its
12 x 12 matrices: they are the slots of a workspace that the caller keeps
(:func:`workspace`), and the step's result is written into the caller's state and
covariance.  Interpreted, the loops would be slow, so fmus/estimator/kalman.py puts
numpy's one-call equivalents in place of the helpers (the same operations).
"""
import numpy as np

from ..common.rigid_body_kernel import finite_length
from .kalman_flow_kernel_prediction import lyapunov_flow_into, predict_into
from .kalman_flow_kernel_update import correct_into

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


#pythran export predict(float[:], float[:,:] order(C), float[:], float, float[:], float[:], float[:], float[:], float[:,:] order(C))
def predict(state, covariance, tau, h, drag, inverse_mass, added_mass, current_ned, process):
    """Flow 1 (kalman_flow_kernel_prediction.predict_into), returning (x^, P) predicted."""
    work = workspace(state.shape[0])
    new_state = predict_in_workspace(state, covariance, tau, h, drag, inverse_mass, added_mass,
                                     current_ned, process, work)
    return new_state, work[PREDICTED].copy()


#pythran export correct(float[:], float[:,:] order(C), float[:], float[:], int[:], int[:])
def correct(state, covariance, measurement, variance, measured, angles):
    """Flow 2 (kalman_flow_kernel_update.correct_into), returning (x^, P) corrected."""
    n = state.shape[0]
    work = workspace(n)
    predicted = work[PREDICTED]
    predicted[:, :] = covariance
    new_state = np.empty(n)
    new_covariance = np.empty((n, n))
    correct_in_workspace(state, predicted, measurement, variance, measured, angles, work, new_state,
                         new_covariance)
    return new_state, new_covariance


def predict_in_workspace(state, covariance, tau, h, drag, inverse_mass, added_mass, current_ned,
                         process, work):
    """Flow 1 on the slots of ``work``: the predicted x^ returned, P into work[PREDICTED]."""
    return predict_into(state, covariance, tau, h, drag, inverse_mass, added_mass, current_ned, process,
                        work[FLOWED], work[PRODUCT], work[TERM], work[TOTAL], work[PREDICTED])


def correct_in_workspace(state, covariance, measurement, variance, measured, angles, work, new_state,
                         new_covariance):
    """Flow 2 with the slots of ``work`` as its scratch (``covariance`` is work[PREDICTED])."""
    correct_into(state, covariance, measurement, variance, measured, angles, work[JOSEPH], work[JOSEPH_P],
                 work[JOSEPH_P_T], work[CORRECTED_T], work[NOISE], new_state, new_covariance)


def step_into(state, covariance, tau, h, measurement, drag, inverse_mass, added_mass, current_ned,
              process, variance, measured, angles, work):
    """One filter step of size h: flow 1, then flow 2 (the Lie-Trotter split of eqs 36-37,
    kalman.py), x^ and P replaced by the result in place."""
    predicted = predict_in_workspace(state, covariance, tau, h, drag, inverse_mass, added_mass,
                                     current_ned, process, work)
    correct_in_workspace(predicted, work[PREDICTED], measurement, variance, measured, angles, work, state,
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


#pythran export filter_step_batch(float[:,:] order(C), float[:,:,:] order(C), float[:,:] order(C), float, float[:], float[:,:,:] order(C), float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), float[:,:,:] order(C), float[:,:] order(C), int[:], int[:])
def filter_step_batch(states, covariances, inputs, h, thrust_max, allocation, drag, inverse_mass,
                      added_mass, current_ned, process, variance, measured, angles):
    """:func:`filter_step_into` of every run of an ensemble (fmus/common/ensemble_models.py):
    the leading axis of each array argument is the run; ``states`` and ``covariances``
    are replaced by the step's result, row r of the result is run r's [x^, diag(P)].  Each
    run is the same call as its FMU's, so the same numbers to the bit.  A failure in any
    run raises for the whole call, before that run's x^ and P are written; the caller
    then steps the runs one by one."""
    runs = states.shape[0]
    n = states.shape[1]
    work = workspace(n)
    results = np.empty((runs, 2 * n))
    for r in range(runs):
        state = states[r].copy()
        covariance = covariances[r].copy()
        values = filter_step_into(state, covariance, inputs[r].copy(), h, thrust_max[r], allocation[r].copy(),
                                  drag[r].copy(), inverse_mass[r].copy(), added_mass[r].copy(),
                                  current_ned[r].copy(), process[r].copy(), variance[r].copy(), measured,
                                  angles, work)
        for i in range(n):
            states[r, i] = state[i]
            for j in range(n):
                covariances[r, i, j] = covariance[i, j]
        for i in range(2 * n):
            results[r, i] = values[i]
    return results
