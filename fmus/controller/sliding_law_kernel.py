"""Kernel: the tracking errors in the body frame, Slotine's sliding-mode law (eqs 17-33)
and the allocation of a demanded force and moment to the six motors (eq 14).

See fmus/controller/sliding_mode.py for the law as a whole,
fmus/controller/allocation.py for the allocation modes, and
fmus/common/rigid_body_kernel.py for what a kernel module is (plain numpy that
Pythran compiles ahead of time).  M and C are diagonal (eqs 10-11), so
eqs 19-22 and 31 are evaluated degree of freedom by degree of freedom.
"""
import math

import numpy as np

from ..common.rigid_body_kernel import (euler_rate_inverse_dot_rows, euler_rate_inverse_rows,
                                        euler_rate_rows, finite_length, matvec3, rotation_rows,
                                        transposed_matvec3, wrap_angle)


#: Where each signal starts in a controller's 30 inputs, in the contract's order
#: [pose_d, rate_d, acceleration_d, state] (docs/interfaces.md); read from this source
#: module by sliding_mode.contract_inputs (the compiled twin has no constants).
POSE_D = 0
RATE_D = 6
ACCELERATION_D = 12
STATE = 18


def cross(a0, a1, a2, b0, b1, b2):
    """[a0 a1 a2] x [b0 b1 b2]."""
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


#pythran export body_frame_errors(float[:], float[:], float[:], float[:])
def body_frame_errors(state, pose_d, rate_d, acceleration_d):
    """Pose error rotated into the body frame by J^-1 of eq 3 (eq 19's x_b), its
    exact rate from the fed-back velocities (no numerical differentiation of
    noisy signals), the velocity error q~ = nu - nu_d and the desired body
    acceleration nu_d_dot; four 6-vectors.

    d/dt (R' a) = R' a_dot - omega x (R' a) and d/dt (T^-1 b) = T^-1 b_dot + (d T^-1/dt) b.
    """
    phi, theta, psi = state[9], state[10], state[11]
    p, q, r = state[3], state[4], state[5]
    rotation = rotation_rows(phi, theta, psi)                          # R123 (eq 4); R' below
    t_inverse = euler_rate_inverse_rows(phi, theta)                    # T^-1 (eq 5)
    euler_rates = matvec3(euler_rate_rows(phi, theta), p, q, r)        # T omega (eq 3)
    t_inverse_dot = euler_rate_inverse_dot_rows(phi, theta, euler_rates[0], euler_rates[1])

    ex, ey, ez = state[6] - pose_d[0], state[7] - pose_d[1], state[8] - pose_d[2]
    angle_error = (wrap_angle(phi - pose_d[3]), wrap_angle(theta - pose_d[4]),
                   wrap_angle(psi - pose_d[5]))
    linear_error = transposed_matvec3(rotation, ex, ey, ez)
    angular_error = matvec3(t_inverse, angle_error[0], angle_error[1], angle_error[2])
    desired_linear = transposed_matvec3(rotation, rate_d[0], rate_d[1], rate_d[2])
    desired_angular = matvec3(t_inverse, rate_d[3], rate_d[4], rate_d[5])
    linear_rate = transposed_matvec3(rotation, acceleration_d[0], acceleration_d[1], acceleration_d[2])
    linear_transport = cross(p, q, r, desired_linear[0], desired_linear[1], desired_linear[2])
    angular_rate = matvec3(t_inverse, acceleration_d[3], acceleration_d[4], acceleration_d[5])
    angular_transport = matvec3(t_inverse_dot, rate_d[3], rate_d[4], rate_d[5])
    pose_transport = cross(p, q, r, linear_error[0], linear_error[1], linear_error[2])
    angle_transport = matvec3(t_inverse_dot, angle_error[0], angle_error[1], angle_error[2])

    dofs = pose_d.shape[0]                   # 6; read from a shape, so not unrolled (docs/kernels.md)
    pose_error = np.empty(dofs)
    nu_d = np.empty(dofs)
    nu_d_dot = np.empty(dofs)
    pose_error_transport = np.empty(dofs)
    for i in range(dofs // 2):
        pose_error[i] = linear_error[i]
        pose_error[3 + i] = angular_error[i]
        nu_d[i] = desired_linear[i]
        nu_d[3 + i] = desired_angular[i]
        nu_d_dot[i] = linear_rate[i] - linear_transport[i]
        nu_d_dot[3 + i] = angular_rate[i] + angular_transport[i]
        pose_error_transport[i] = -pose_transport[i]
        pose_error_transport[3 + i] = angle_transport[i]
    velocity_error = state[:6] - nu_d
    return pose_error, velocity_error + pose_error_transport, velocity_error, nu_d_dot


def speed_limit(v0, v1, v2, d0, d1, d2, limit):
    """lim(v) = v / sqrt(1 + |v|^2 / V^2) of one 3-vector v with V = ``limit``, and its
    rate for v_dot = d: lim_dot = g d - g^3 (v . d) / V^2 v, g = 1 / sqrt(1 + |v|^2 / V^2).
    lim(v) = v (1 - |v|^2 / (2 V^2) + ...) near 0, |lim(v)| < V always, and its
    direction is v's; ``limit`` 0 means no limit, lim(v) = v."""
    if limit > 0.0:
        square = limit * limit
        g = 1.0 / math.sqrt(1.0 + (v0 * v0 + v1 * v1 + v2 * v2) / square)
        along = g * g * g * (v0 * d0 + v1 * d1 + v2 * d2) / square
        return (g * v0, g * v1, g * v2, g * d0 - along * v0, g * d1 - along * v1, g * d2 - along * v2)
    return (v0, v1, v2, d0, d1, d2)


#pythran export layer_switch(float, float)
def layer_switch(s, phi):
    """sat(s / phi) of eqs 21-22 for one DOF; phi = 0 means sgn(s), with sgn(0) = 0."""
    if phi > 0.0:
        return min(max(s / phi, -1.0), 1.0)
    return float(s > 0.0) - float(s < 0.0)


#pythran export allocate(float[:], float[:,:] order(C), float, int)
def allocate(tau, allocation_inverse, thrust_max, mode):
    """Motor forces f for the demanded wrench tau = [F; T] under |f_i| <= thrust_max
    (fmus/controller/allocation.py names the modes):

        0  f = sat(B^-1 tau), each motor clipped on its own (the direction of B f is lost)
        1  f = a B^-1 tau, a = min(1, thrust_max / max_i |(B^-1 tau)_i|): the whole
           wrench scaled, B f = a tau
        2  moments first: f_T = B^-1 [0; T] (scaled down as in 1 if it alone does not
           fit), then f = f_T + a B^-1 [F; 0] with the largest a in [0, 1] that fits:
           B f = [a F; T] (or [0; b T])
        3  each group of motors scaled on its own, as in 1: motors i and j are in one
           group when B^-1 drives both from one component of tau (motor_groups); for
           Subjugator the three pairs (surge: X and N, sway: Y and K, heave: Z and M),
           so every component of B f keeps its sign and each pair's (force, moment)
           its direction, and one saturated pair does not slow the others

    Any other mode is refused (ValueError).
    """
    motors = tau.shape[0]                    # 6; read from a shape, so the loops are not unrolled
    half = motors // 2
    forces = np.empty(motors)
    if mode == 0:
        for i in range(motors):
            total = 0.0
            for j in range(motors):
                total += allocation_inverse[i, j] * tau[j]
            forces[i] = min(max(total, -thrust_max), thrust_max)
        return forces
    if mode == 1:
        largest = 0.0
        for i in range(motors):
            total = 0.0
            for j in range(motors):
                total += allocation_inverse[i, j] * tau[j]
            forces[i] = total
            largest = max(largest, abs(total))
        if largest > thrust_max:
            scale = thrust_max / largest
            for i in range(motors):              # the clip only removes round-off
                forces[i] = min(max(forces[i] * scale, -thrust_max), thrust_max)
        return forces
    if mode == 2:
        moment = np.empty(motors)
        force = np.empty(motors)
        largest = 0.0
        for i in range(motors):
            total_force = 0.0
            total_moment = 0.0
            for j in range(half):
                total_force += allocation_inverse[i, j] * tau[j]
                total_moment += allocation_inverse[i, half + j] * tau[half + j]
            force[i] = total_force
            moment[i] = total_moment
            largest = max(largest, abs(total_moment))
        if largest > thrust_max:             # the moment alone does not fit: scale it, no force
            scale = thrust_max / largest
            for i in range(motors):
                forces[i] = min(max(moment[i] * scale, -thrust_max), thrust_max)
            return forces
        share = 1.0                          # the largest share of F that fits beside T
        for i in range(motors):
            if force[i] > 0.0:
                share = min(share, (thrust_max - moment[i]) / force[i])
            elif force[i] < 0.0:
                share = min(share, (-thrust_max - moment[i]) / force[i])
        share = max(share, 0.0)
        for i in range(motors):
            forces[i] = min(max(moment[i] + share * force[i], -thrust_max), thrust_max)
        return forces
    if mode == 3:
        group = motor_groups(allocation_inverse)
        for i in range(motors):
            total = 0.0
            for j in range(motors):
                total += allocation_inverse[i, j] * tau[j]
            forces[i] = total
        for g in range(motors):
            largest = 0.0
            for i in range(motors):
                if group[i] == g:
                    largest = max(largest, abs(forces[i]))
            if largest > thrust_max:
                scale = thrust_max / largest
                for i in range(motors):          # the clip only removes round-off
                    if group[i] == g:
                        forces[i] = min(max(forces[i] * scale, -thrust_max), thrust_max)
        return forces
    raise ValueError("allocation mode = %d: expected 0, 1, 2 or 3" % mode)


#pythran export motor_groups(float[:,:] order(C))
def motor_groups(allocation_inverse):
    """The label (0-5, the smallest motor index of its group) of each motor's group:
    motors i and j share a group when some component of tau drives both
    (B^-1[i, k] and B^-1[j, k] both non-zero), and the groups are the connected sets
    of that relation."""
    motors = allocation_inverse.shape[0]     # 6; read from a shape, so the loops are not unrolled
    group = np.arange(motors)
    changed = True
    while changed:
        changed = False
        for k in range(motors):
            low = motors
            for i in range(motors):
                if allocation_inverse[i, k] != 0.0:
                    low = min(low, group[i])
            for i in range(motors):
                if allocation_inverse[i, k] != 0.0 and group[i] != low:
                    for j in range(motors):       # relabel i's whole group
                        if group[j] == group[i] and j != i:
                            group[j] = low
                    group[i] = low
                    changed = True
    return group


#pythran export sliding_mode(float[:], float[:], float[:], float[:], float[:], float[:], float[:], float[:], float[:], float[:], float, float[:,:] order(C), float, int, float, float)
def sliding_mode(state, pose_d, rate_d, acceleration_d, lam, eta, phi, mass, added_mass, drag,
                 uncertainty_bound, allocation_inverse, thrust_max, allocation_mode,
                 approach_speed, approach_rate):
    """Motor forces f and the sliding variable s of one instant:

        s = q~ + lim(Lambda x_b)                           (eq 19)
        a_r = nu_d_dot - d/dt lim(Lambda x_b)              (reference acceleration)
        tau^ = M^ a_r + C^(nu) nu                            (eq 20)
        K = F + eta,  F = bound (|M_a^ a_r| + |C^(nu) nu|)   (eq 31)
        tau = tau^ - K sat(s / phi)                          (eqs 21-22)
        f = allocate(tau) within +-thrust_max                (eq 14, under saturation)

    lim limits the speed the surface asks for (speed_limit), on the linear
    components to ``approach_speed`` (m/s) and on the angular ones to
    ``approach_rate`` (rad/s); 0 is no limit, lim(v) = v, the printed eq 19.
    ``mass`` is the nominal M^ (rigid body plus added mass), ``added_mass``
    its hydrodynamic part, which with the drag is what the bound covers.
    ``allocation_mode`` is allocate's mode.
    """
    pose_error, pose_error_dot, velocity_error, nu_d_dot = body_frame_errors(
        state, pose_d, rate_d, acceleration_d)
    dofs = lam.shape[0]                      # 6; read from a shape, so not unrolled (docs/kernels.md)
    shaped = np.empty(dofs)                  # lim(Lambda x_b) and its rate
    shaped_rate = np.empty(dofs)
    for j in range(0, dofs, 3):
        a0, a1, a2, b0, b1, b2 = speed_limit(
            lam[j] * pose_error[j], lam[j + 1] * pose_error[j + 1], lam[j + 2] * pose_error[j + 2],
            lam[j] * pose_error_dot[j], lam[j + 1] * pose_error_dot[j + 1],
            lam[j + 2] * pose_error_dot[j + 2], approach_speed if j == 0 else approach_rate)
        shaped[j], shaped[j + 1], shaped[j + 2] = a0, a1, a2
        shaped_rate[j], shaped_rate[j + 1], shaped_rate[j + 2] = b0, b1, b2
    s = np.empty(dofs)
    tau = np.empty(dofs)
    for i in range(dofs):
        s[i] = velocity_error[i] + shaped[i]
        reference_acceleration = nu_d_dot[i] - shaped_rate[i]
        hydrodynamic_drag = drag[i] * abs(state[i]) * state[i]
        equivalent = mass[i] * reference_acceleration + hydrodynamic_drag
        bound = uncertainty_bound * (abs(added_mass[i] * reference_acceleration) + abs(hydrodynamic_drag))
        tau[i] = equivalent - (bound + eta[i]) * layer_switch(s[i], phi[i])
    return allocate(tau, allocation_inverse, thrust_max, allocation_mode), s


#pythran export sliding_mode_outputs(float list, float[:], float[:], float[:], float[:], float[:], float[:], float, float[:,:] order(C), float, int, float, float)
def sliding_mode_outputs(inputs, lam, eta, phi, mass, added_mass, drag, uncertainty_bound,
                         allocation_inverse, thrust_max, allocation_mode, approach_speed, approach_rate):
    """[f, s] of :func:`sliding_mode` from a controller's 30 inputs as the FMU holds them:
    a list in the contract's order (POSE_D, RATE_D, ACCELERATION_D, STATE), taken in one
    call (no numpy array made in Python), and returned as a list.  A non-finite input is
    refused with ValueError (finite_length): the FMU leaves that check to this call
    (SubjugatorSlave.kernel_checks_real_inputs) and then names the input."""
    state = np.empty(finite_length(inputs) - STATE)
    pose_d = np.empty(6)
    rate_d = np.empty(6)
    acceleration_d = np.empty(6)
    for i in range(pose_d.shape[0]):         # not range(6): a literal bound is unrolled
        pose_d[i] = inputs[POSE_D + i]
        rate_d[i] = inputs[RATE_D + i]
        acceleration_d[i] = inputs[ACCELERATION_D + i]
    for i in range(state.shape[0]):
        state[i] = inputs[STATE + i]
    forces, s = sliding_mode(state, pose_d, rate_d, acceleration_d, lam, eta, phi, mass, added_mass,
                             drag, uncertainty_bound, allocation_inverse, thrust_max, allocation_mode,
                             approach_speed, approach_rate)
    outputs = [0.0] * (forces.shape[0] + s.shape[0])
    for i in range(forces.shape[0]):
        outputs[i] = float(forces[i])                # (Python floats when interpreted too)
    for i in range(s.shape[0]):
        outputs[forces.shape[0] + i] = float(s[i])
    return outputs


#pythran export sliding_mode_outputs_batch(float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), float[:,:] order(C), float[:], float[:,:,:] order(C), float[:], int, float[:], float[:])
def sliding_mode_outputs_batch(inputs, lam, eta, phi, mass, added_mass, drag, uncertainty_bound,
                               allocation_inverse, thrust_max, allocation_mode, approach_speed,
                               approach_rate):
    """:func:`sliding_mode_outputs` of every run of an ensemble (fmus/common/ensemble_models.py):
    the leading axis of each array argument is the run, row r of the result is run r's
    [f, s], the same call as its FMU's, so the same numbers to the bit.  A non-finite input
    in any run raises for the whole call; the caller then steps the runs one by one."""
    runs = inputs.shape[0]
    width = 2 * lam.shape[1]
    results = np.empty((runs, width))
    for r in range(runs):
        outputs = sliding_mode_outputs(inputs[r].copy(), lam[r].copy(), eta[r].copy(), phi[r].copy(),
                                       mass[r].copy(), added_mass[r].copy(), drag[r].copy(),
                                       uncertainty_bound[r], allocation_inverse[r].copy(), thrust_max[r],
                                       allocation_mode, approach_speed[r], approach_rate[r])
        for i in range(width):
            results[r, i] = outputs[i]
    return results
