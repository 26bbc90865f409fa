"""Kernel: one communication step of the paper's plant (eqs 1-15 and 35), no effect on.

The plant with every effect off (plant_fmu.py: its defaults) does at each step what
this function does in one call: each motor command clipped to +-thrust_max (IV.B),
the thrust map tau = B f (eq 12), ``steps`` RK4 steps of eqs 3 and 9
(rigid_body_kernel.rk4_steps), roll and yaw wrapped, and the noisy measurements of
eq 35, z = H x + sigma n with the measured angles wrapped.  These are the IEEE
operations of the plant's general path, in its order (B f summed in index order, as
VehicleDynamics.thrust_to_tau sums it), so both paths give the same outputs bit for
bit; this one costs one Python call a step instead of a dozen
(tests/unit/test_plant_effects.py compares them).

See fmus/common/rigid_body_kernel.py for what a kernel module is, and docs/kernels.md for
why the loops take their bounds from shapes and the matrix is declared order(C) (compile
time).
"""
import numpy as np

from ..common.rigid_body_kernel import finite_length, rk4_steps, wrap_angle

ROLL = 9                              # indices of roll and yaw in the state (eq 2)
YAW = 11
LARGEST = 1.7976931348623157e308    # np.finfo(float).max


#pythran export paper_step(float list, float list, float, float[:,:] order(C), float, int, float[:], float[:], float[:], float[:], float[:], float[:], int[:], int[:])
def paper_step(state, commands, thrust_max, allocation, dt, steps, drag, inverse_mass, added_mass,
               current_ned, noise_std, noise, measured, angles):
    """[x+ (12), z (measured.shape[0]), f (6)]: the state at the end of the step, its
    measurements (eq 35, ``noise`` the step's standard normal draws) and the applied
    motor forces.  ``state`` and ``commands`` are lists, as the FMU holds them (no numpy
    array made in Python), and the result is a list.  A state that is not finite is
    returned unwrapped, for the caller's message to name its value.  A motor command that
    is not finite is refused with ValueError (finite_length): the FMU leaves that check to
    this call (SubjugatorSlave.kernel_checks_real_inputs) and then names the input."""
    motors = finite_length(commands)             # (a bound from a length: the loops stay loops)
    start = np.empty(len(state))
    for i in range(len(state)):
        start[i] = state[i]
    applied = np.empty(motors)
    for i in range(motors):
        f = commands[i]
        applied[i] = -thrust_max if f < -thrust_max else (thrust_max if f > thrust_max else f)
    tau = np.empty(allocation.shape[0])                            # eq 12, tau = B f
    for i in range(allocation.shape[0]):
        total = 0.0
        for j in range(motors):
            total += allocation[i, j] * applied[j]
        tau[i] = total
    x = rk4_steps(start, tau, dt, steps, drag, inverse_mass, added_mass, current_ned)
    if abs(x[ROLL]) <= LARGEST:                                    # finite
        x[ROLL] = wrap_angle(x[ROLL])
    if abs(x[YAW]) <= LARGEST:
        x[YAW] = wrap_angle(x[YAW])
    m = measured.shape[0]
    values = [0.0] * (x.shape[0] + m + motors)     # (Python floats when interpreted too)
    for i in range(x.shape[0]):
        values[i] = float(x[i])
    for j in range(m):                                             # eq 35
        values[12 + j] = float(x[measured[j]] + noise_std[j] * noise[j])
    for j in angles:
        values[12 + j] = wrap_angle(values[12 + j])
    for i in range(motors):
        values[12 + m + i] = float(applied[i])
    return values


#pythran export paper_step_batch(float[:,:] order(C), float[:,:] order(C), float[:], float[:,:,:] order(C), float, int, float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), int[:], int[:])
def paper_step_batch(states, commands, thrust_max, allocation, dt, steps, drag, inverse_mass,
                     added_mass, current_ned, noise_std, noise, measured, angles):
    """:func:`paper_step` of every run of an ensemble (fmus/common/ensemble_models.py): the
    leading axis of each array argument is the run, row r of the result is run r's
    [x+, z, f].  Each run is the same call of :func:`paper_step`, so a run's numbers are
    those of its FMU to the bit.  A non-finite command or a pitch at +-90 deg in any run
    raises for the whole call; the caller then steps the runs one by one to find it."""
    runs = states.shape[0]
    width = states.shape[1] + measured.shape[0] + commands.shape[1]
    results = np.empty((runs, width))
    for r in range(runs):
        values = paper_step(states[r].copy(), commands[r].copy(), thrust_max[r], allocation[r].copy(), dt,
                            steps, drag[r].copy(), inverse_mass[r].copy(), added_mass[r].copy(),
                            current_ned[r].copy(), noise_std[r].copy(), noise[r].copy(), measured, angles)
        for i in range(width):
            results[r, i] = values[i]
    return results
