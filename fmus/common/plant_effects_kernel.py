"""Kernel: the plant's equations of motion with the effects the paper's model leaves out.

The paper's model (eqs 3, 7-11, rigid_body_kernel.py) has a diagonal mass matrix,
quadratic drag only, no Coriolis-centripetal and no restoring terms, and
instantaneous thrusters.  The true vehicle of fmus/plant may have, each switched
on by a parameter (fmus/common/plant_effects.py):

    M nu_dot = B f + tau_d - C_RB(nu) nu - C_A(nu_r) nu_r - D_L nu_r - D_Q(nu_r) nu_r
               - g(eta) + M_A nu_c_dot                    Fossen 2011 section 8.3, relative-velocity
                                                           form (M_RB nu_dot + M_A nu_r_dot + ...);
                                                           paper eq 9 when C = g = D_L = 0
    M = M_RB + M_A,  M_RB = [[m I, -m S(r_g)], [m S(r_g), I_o]]     Fossen 2011 eq 3.44 (S: eq 2.10)
    nu_r = nu - [R' v_c ; 0]                               Fossen 2011 eq 8.157; paper eq 7
    nu_c_dot = [-omega x R' v_c ; 0]   (v_c constant in NED over the step)   Fossen 2011 eq 8.141
    C(nu) nu = [omega x a ; v x a + omega x b],  [a ; b] = M nu
                                                           Fossen 2011 eq 3.46 (M_RB, nu),
                                                           eq 6.43 (M_A, nu_r)
    g(eta): W = m g, B = buoyancy_ratio W, CB at CO        Fossen 2011 eq 4.6 (r_b = 0)
    D_L = diag(linear damping)                             Fossen 2011 eq 6.62
    D_Q(nu_r) nu_r = d_i |nu_r,i| nu_r,i                    paper eqs 8, 11
    f_dot = (f_target - f) / T                             thruster model 0: a first-order lag
                                                           (behind the dead zone of effects_step)
    Omega_dot = (C_q / J) (f_target / C_t - Omega |Omega|),  f = C_t Omega |Omega|
                                                           thruster model 1: the quadratic propeller
                                                           with motor dynamics of Yoerger, Cooke &
                                                           Slotine, IEEE J. Oceanic Eng. 15(3), 1990,
                                                           J Omega_dot = tau_m - C_q Omega |Omega|,
                                                           the motor torque tau_m = (C_q / C_t) f_target
                                                           (the steady thrust is the command)
    eta_dot = J(eta) nu                                    paper eq 3 (rigid_body_kernel.pose_rate)

State x = [nu (6), eta (6), thruster state (6)]: the thrust f with the lag, the propeller
speeds Omega (rad/s) with the propeller model; with neither the thrust is f_target and
x[12:] is left as it is.  Products are written out: the twin is built without BLAS
(docs/kernels.md).

``effects_step`` is a whole communication step of the plant with any effect on, in one
call from Python (as paper_plant_kernel.paper_step is with none): the motor saturation
and the thruster map, the force noise, RK4 (``effects_rk4`` with a structural effect,
rigid_body_kernel.rk4_steps without), the Gauss-Markov current, the bias random walks,
the biased noisy measurements of eq 35, and which sensor groups sample them
(``sample_groups``: their clocks and dropouts).  A DVL ping, whose draws depend on its
bottom lock, is made by fmus/plant/plant_fmu.py when the step says it is due.
"""
import math

import numpy as np

from .rigid_body_kernel import (euler_rate_rows, pose_rate_into, rk4_combine_into, rk4_stage_into,
                                rk4_steps, rotation_rows, wrap_angle)

ROLL = 9                              # indices of roll and yaw in the state (eq 2)
YAW = 11
LARGEST = 1.7976931348623157e308    # np.finfo(float).max
# effects_step's ``settings``: the step's constants at these positions (plant_stepping_fmu.py
# builds them), and its ``flags``: which effects act, 0 or 1 each.
# (One assignment a name: Pythran refuses a top-level unpacking.)
THRUST_MAX = 0
DEADBAND = 1
REVERSE_RATIO = 2
DT = 3
LAG = 4
GM_DECAY = 5
GM_DRIVE = 6
GYRO_WALK = 7
COMPASS_WALK = 8
CURRENT_NORTH = 9
CURRENT_EAST = 10
PROPELLER_GAIN = 11                 # C_q / J, 1/rad (0: no propeller model)
THRUST_COEFFICIENT = 12             # C_t, N.s2/rad2
STRUCTURAL = 0
FORCE_NOISE = 1
GAUSS_MARKOV = 2
GYRO_WALKS = 3
COMPASS_WALKS = 4
BIASED = 5
DVL = 6
PROPELLER = 7
SAMPLE_MARGIN = 1e-9                # s: a sample due at k T is taken at t >= k T - this


def matvec6(m, a):
    """m @ a for a 6x6 matrix and a 6-vector, written out (no BLAS in the twin)."""
    out = np.zeros(6)
    for i in range(6):
        total = 0.0
        for j in range(6):
            total += m[i, j] * a[j]
        out[i] = total
    return out


def coriolis_terms(a0, a1, a2, b0, b1, b2, u, v, w, p, q, r):
    """C(nu) nu of the skew-symmetric parametrisation of C from M (Fossen 2011 eq 3.46):
    [omega x a ; v x a + omega x b] with [a ; b] = M nu, as a 6-tuple."""
    return (q * a2 - r * a1, r * a0 - p * a2, p * a1 - q * a0,
            v * a2 - w * a1 + q * b2 - r * b1,
            w * a0 - u * a2 + r * b0 - p * b2,
            u * a1 - v * a0 + p * b1 - q * b0)


def restoring_forces(phi, theta, restoring):
    """g(eta) of a submerged body with its CB at CO (Fossen 2011 eq 4.6 with r_b = 0), as a
    6-tuple; restoring = [W, B, x_g, y_g, z_g]."""
    weight, buoyancy = restoring[0], restoring[1]
    xg, yg, zg = restoring[2] * weight, restoring[3] * weight, restoring[4] * weight
    sth, cth, sph, cph = math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi)
    net = weight - buoyancy
    return (net * sth, -net * cth * sph, -net * cth * cph,
            -yg * cth * cph + zg * cth * sph,
            zg * sth + xg * cth * cph,
            -xg * cth * sph - yg * sth)


def effects_derivative_into(x, target, lag, propeller, allocation, tau_disturbance, drag, linear_damping,
                            mass_inverse, m_rb, added_mass, coriolis, restoring, current_ned, out):
    """d/dt [nu, eta, thruster state] of the module docstring's equations into out (0 for
    the thruster state without lag or propeller; ``propeller`` = [C_q / J, C_t], empty
    without).  Written with scalars and few arrays of its own: it runs four times per RK4
    step.  (The 6 x 6 products stay in matvec6: a loop nest over literal bounds written
    here is unrolled by Pythran, and the kernel then took over ten minutes to compile.)"""
    thrust = np.empty(6)         # the lag state, C_t Omega |Omega|, or the target (a copy: one array type)
    spinning = propeller.shape[0] > 0
    for i in range(6):
        if spinning:
            thrust[i] = propeller[1] * x[12 + i] * abs(x[12 + i])
        elif lag > 0.0:
            thrust[i] = x[12 + i]
        else:
            thrust[i] = target[i]
    force = matvec6(allocation, thrust)
    for i in range(6):
        force[i] += tau_disturbance[i]
    rotation = rotation_rows(x[9], x[10], x[11])
    c0, c1, c2 = current_ned[0], current_ned[1], current_ned[2]
    cu = rotation[0][0] * c0 + rotation[1][0] * c1 + rotation[2][0] * c2       # R' v_c, eq 8.157
    cv = rotation[0][1] * c0 + rotation[1][1] * c1 + rotation[2][1] * c2
    cw = rotation[0][2] * c0 + rotation[1][2] * c1 + rotation[2][2] * c2
    u, v, w, p, q, r = x[0], x[1], x[2], x[3], x[4], x[5]
    relative = (u - cu, v - cv, w - cw, p, q, r)
    current_rate = (-(q * cw - r * cv), -(r * cu - p * cw), -(p * cv - q * cu))      # eq 8.141
    for i in range(6):
        nr = relative[i]
        force[i] -= drag[i] * abs(nr) * nr + linear_damping[i] * nr
        if i < 3:
            force[i] += added_mass[i] * current_rate[i]
    if coriolis != 0:
        ab = matvec6(m_rb, x)                                                           # M_RB nu
        rigid = coriolis_terms(ab[0], ab[1], ab[2], ab[3], ab[4], ab[5], u, v, w, p, q, r)   # C_RB(nu) nu, eq 3.46
        ur, vr, wr = relative[0], relative[1], relative[2]
        added = coriolis_terms(added_mass[0] * ur, added_mass[1] * vr, added_mass[2] * wr,
                               added_mass[3] * p, added_mass[4] * q, added_mass[5] * r,
                               ur, vr, wr, p, q, r)                                   # C_A(nu_r) nu_r, eq 6.43
        for i in range(6):
            force[i] -= rigid[i] + added[i]
    if restoring[0] != restoring[1] or restoring[2] != 0.0 or restoring[3] != 0.0 or restoring[4] != 0.0:
        g = restoring_forces(x[9], x[10], restoring)                                   # g(eta), eq 4.6
        for i in range(6):
            force[i] -= g[i]
    out[:6] = matvec6(mass_inverse, force)
    pose_rate_into(rotation, euler_rate_rows(x[9], x[10]), x, out)                     # eq 3
    for i in range(6):
        if spinning:
            speed = x[12 + i]
            out[12 + i] = propeller[0] * (target[i] / propeller[1] - speed * abs(speed))
        else:
            out[12 + i] = (target[i] - x[12 + i]) / lag if lag > 0.0 else 0.0


#pythran export effects_derivative(float[:], float[:], float, float[:], float[:,:] order(C), float[:], float[:], float[:], float[:,:] order(C), float[:,:] order(C), float[:], int, float[:], float[:])
def effects_derivative(x, target, lag, propeller, allocation, tau_disturbance, drag, linear_damping,
                       mass_inverse, m_rb, added_mass, coriolis, restoring, current_ned):
    """d/dt [nu, eta, thruster state] of the module docstring's equations."""
    out = np.empty(18)
    effects_derivative_into(x, target, lag, propeller, allocation, tau_disturbance, drag, linear_damping,
                            mass_inverse, m_rb, added_mass, coriolis, restoring, current_ned, out)
    return out


#pythran export effects_rk4(float[:], float[:], float, int, float, float[:], float[:,:] order(C), float[:], float[:], float[:], float[:,:] order(C), float[:,:] order(C), float[:], int, float[:], float[:])
def effects_rk4(x, target, dt, steps, lag, propeller, allocation, tau_disturbance, drag, linear_damping,
                mass_inverse, m_rb, added_mass, coriolis, restoring, current_ned):
    """``steps`` classical RK4 steps of size dt of :func:`effects_derivative`, the thrust
    target, the disturbance and the current held (zero-order hold over the step): the
    stages of rigid_body_kernel.rk4_steps, written in place by its helpers, with one call
    site of the derivative (with four, g++ took over ten minutes on this kernel)."""
    y = x.copy()
    slopes = np.empty((4, y.shape[0]))                   # k1 .. k4
    stage = np.empty(y.shape[0])
    for _ in range(steps):
        for k in range(slopes.shape[0]):
            rk4_stage_into(y, slopes, k, dt, stage)
            effects_derivative_into(stage, target, lag, propeller, allocation, tau_disturbance, drag,
                                    linear_damping, mass_inverse, m_rb, added_mass, coriolis, restoring,
                                    current_ned, slopes[k])
        rk4_combine_into(y, slopes, dt)
    return y


#pythran export measurements(float[:], float[:], float[:], float[:], int[:], int[:], int[:], int)
def measurements(state, environment, noise_std, noise, measured, angles, biased_positions, biased):
    """Eq 35 with the sensor biases: z_j = (x[measured_j] (+ bias)) + sigma_j n_j, the
    measured angles wrapped.  environment = [current_gm (2), gyro bias (3), compass bias];
    biased_positions = the gyro p q r and the compass among the measurements."""
    m = measured.shape[0]
    z = np.empty(m)
    for j in range(m):
        z[j] = state[measured[j]]
    if biased:
        gyros = biased_positions.shape[0] - 1
        for k in range(gyros):
            z[biased_positions[k]] += environment[2 + k]
        z[biased_positions[gyros]] += environment[2 + gyros]
    for j in range(m):
        z[j] = z[j] + noise_std[j] * noise[j]
    for j in angles:
        z[j] = wrap_angle(z[j])
    return z


#pythran export sample_groups(float[:], float, float[:], int[:], float[:], int[:], float[:], float[:], int[:], int)
def sample_groups(z, elapsed, periods, next_index, held, counts, uniform, dropout, group_of, dvl):
    """Which sensor groups sample this step's measurements ``z``, ``elapsed`` seconds after
    the start: a group with period T > 0 is due at the first step at or after each multiple
    k T (at most one sample a step; ``next_index`` holds each group's next k), one with
    T = 0 at every step; a due sample is lost with its dropout probability (``uniform``:
    this step's draws, one per group, empty without dropouts).  ``group_of`` gives each
    measurement's group; the last group is the DVL, whose clock runs only if ``dvl`` (its
    ping is the caller's).  Returns (held, the new samples in, as floats) and [counts (of
    the measurement groups; the DVL's is the caller's), next_index, DVL due, DVL sample
    lost]."""
    groups = periods.shape[0]
    index = next_index.copy()
    taken = np.zeros(groups, dtype=np.int64)
    due = np.zeros(groups, dtype=np.int64)
    for i in range(groups):
        if i == groups - 1 and not dvl:
            continue
        period = periods[i]
        if period <= 0.0:
            due[i] = 1
        elif not elapsed < index[i] * period - SAMPLE_MARGIN:
            index[i] = int(math.floor((elapsed + SAMPLE_MARGIN) / period)) + 1
            due[i] = 1
        taken[i] = due[i]
        if uniform.shape[0] > 0 and uniform[i] < dropout[i]:
            taken[i] = 0
    new_held = held.copy()
    for j in range(z.shape[0]):
        if taken[group_of[j]]:
            new_held[j] = z[j]
    integers = np.empty(2 * groups + 2, dtype=np.int64)
    for i in range(groups):
        integers[i] = counts[i] + taken[i] if i < groups - 1 else counts[i]
        integers[groups + i] = index[i]
    integers[2 * groups] = due[groups - 1]
    integers[2 * groups + 1] = 1 if uniform.shape[0] > 0 and uniform[groups - 1] < dropout[groups - 1] else 0
    return new_held, integers


#pythran export effects_step(float[:], float[:], int, float[:], int[:], float[:], float[:], float[:], float[:], float[:], float[:], float[:,:] order(C), float[:], float[:], float[:], float[:,:] order(C), float[:,:] order(C), float[:], int, float[:], float[:], int[:], int[:], int[:], float, float[:], int[:], float[:], int[:], float[:], float[:], int[:])
def effects_step(x, commands, steps, settings, flags, environment, disturbance, current_draws, bias_draws,
                 noise, current_ned, allocation, drag, linear_damping, inverse_mass, mass_inverse, m_rb,
                 added_mass, coriolis, restoring, noise_std, measured, angles, biased_positions,
                 elapsed, periods, next_index, held, counts, uniform, dropout, group_of):
    """One communication step with effects on, from x = [state (12), thruster state (6)]
    and the step's draws (the arrays of the effects that are off are empty):

        f = clip(commands, +-thrust_max) (IV.B); the target thrust: 0 inside the dead
        zone, reverse thrust times reverse_ratio (both no-ops at 0 and 1);
        tau_d = ``disturbance`` (N, N.m: the plant's process noise, held over the step);
        RK4 over the step (module docstring with a structural effect; eqs 3 and 9 with
        tau = B f_target + tau_d, each row summed in index order, without);
        c+ = a c + b n (Gauss-Markov current, exact), bias+ = bias + sqrt(S h) n (walks);
        the measurements (:func:`measurements`) at the end of the step, and which groups
        take them (:func:`sample_groups`, ``elapsed`` seconds after the start).

    Returns [state (12), held measurements (measured.shape[0]), applied (6), thrust (6),
    current NED (3), gyro bias (3), compass bias, current_gm (2), thruster state (6)] and
    sample_groups' integers.  The operations keep one fixed order, the one the plant's reference runs
    pin bit for bit (tests/unit/test_plant_effects.py).  A state that is not finite is
    returned unwrapped, for the caller's message to name its value."""
    motors = commands.shape[0]                   # (bounds from shapes: the loops stay loops)
    limit, deadband, ratio = settings[THRUST_MAX], settings[DEADBAND], settings[REVERSE_RATIO]
    applied = np.empty(motors)
    target = np.empty(motors)
    for i in range(motors):
        f = commands[i]
        f = -limit if f < -limit else (limit if f > limit else f)
        applied[i] = f
        target[i] = 0.0 if (-deadband < f and f < deadband) else (ratio * f if f < 0.0 else f)
    forcing = np.zeros(motors)
    if flags[FORCE_NOISE]:
        forcing[:] = disturbance
    dt, lag = settings[DT], settings[LAG]
    propeller = np.zeros(0)
    if flags[PROPELLER]:
        propeller = np.array([settings[PROPELLER_GAIN], settings[THRUST_COEFFICIENT]])
    state = np.empty(12)
    thrust = target.copy()
    thruster_state = target.copy()
    if flags[STRUCTURAL]:
        y = effects_rk4(x, target, dt, steps, lag, propeller, allocation, forcing, drag, linear_damping,
                        mass_inverse, m_rb, added_mass, coriolis, restoring, current_ned)
        state[:] = y[:12]
        if flags[PROPELLER]:
            thruster_state[:] = y[12:]
            for i in range(motors):
                thrust[i] = propeller[1] * y[12 + i] * abs(y[12 + i])
        elif lag > 0.0:
            thrust[:] = y[12:]
            thruster_state[:] = y[12:]
    else:
        tau = matvec6(allocation, target)                          # eq 12, tau = B f
        if flags[FORCE_NOISE]:
            for i in range(motors):
                tau[i] = tau[i] + forcing[i]
        start = np.empty(12)
        start[:] = x[:12]
        state[:] = rk4_steps(start, tau, dt, steps, drag, inverse_mass, added_mass, current_ned)
    if abs(state[ROLL]) <= LARGEST:                                # finite
        state[ROLL] = wrap_angle(state[ROLL])
    if abs(state[YAW]) <= LARGEST:
        state[YAW] = wrap_angle(state[YAW])
    after = environment.copy()                                     # [current_gm, gyro, compass]
    current = current_ned.copy()
    if flags[GAUSS_MARKOV]:
        a, b = settings[GM_DECAY], settings[GM_DRIVE]
        after[0] = a * environment[0] + b * current_draws[0]
        after[1] = a * environment[1] + b * current_draws[1]
        current[0] = settings[CURRENT_NORTH] + after[0]
        current[1] = settings[CURRENT_EAST] + after[1]
    if flags[GYRO_WALKS]:
        for k in range(3):
            after[2 + k] = environment[2 + k] + settings[GYRO_WALK] * bias_draws[k]
    if flags[COMPASS_WALKS]:
        after[5] = environment[5] + settings[COMPASS_WALK] * bias_draws[bias_draws.shape[0] - 1]
    z = measurements(state, after, noise_std, noise, measured, angles, biased_positions, flags[BIASED])
    new_held, integers = sample_groups(z, elapsed, periods, next_index, held, counts, uniform, dropout,
                                       group_of, flags[DVL])
    m = z.shape[0]
    values = np.empty(12 + m + 3 * motors + 9)
    values[:12] = state
    values[12:12 + m] = new_held
    at = 12 + m
    values[at:at + motors] = applied
    values[at + motors:at + 2 * motors] = thrust
    at += 2 * motors
    values[at:at + 3] = current
    values[at + 3:at + 7] = after[2:]
    values[at + 7] = after[0]
    values[at + 8] = after[1]
    values[at + 9:] = thruster_state
    return values, integers
