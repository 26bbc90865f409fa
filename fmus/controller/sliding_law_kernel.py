"""Kernel: the tracking errors in the body frame and Slotine's sliding-mode law, eqs 17-33.

See fmus/controller/sliding_mode.py for the law as a whole and
fmus/common/rigid_body_kernel.py for what a kernel module is (plain numpy that
Pythran compiles ahead of time).  M and C are diagonal (eqs 10-11), so
eqs 19-22 and 31 are evaluated degree of freedom by degree of freedom.
"""
import numpy as np

from ..common.rigid_body_kernel import (euler_rate_inverse_dot_rows, euler_rate_inverse_rows,
                                        euler_rate_rows, matvec3, rotation_rows,
                                        transposed_matvec3, wrap_angle)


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

    pose_error = np.empty(6)
    nu_d = np.empty(6)
    nu_d_dot = np.empty(6)
    pose_error_transport = np.empty(6)
    for i in range(3):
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


#pythran export layer_switch(float, float)
def layer_switch(s, phi):
    """sat(s / phi) of eqs 21-22 for one DOF; phi = 0 means sgn(s), with sgn(0) = 0."""
    if phi > 0.0:
        return min(max(s / phi, -1.0), 1.0)
    return float(s > 0.0) - float(s < 0.0)


#pythran export sliding_mode(float[:], float[:], float[:], float[:], float[:], float[:], float[:], float[:], float[:], float[:], float, float[:,:], float)
def sliding_mode(state, pose_d, rate_d, acceleration_d, lam, eta, phi, mass, added_mass, drag,
                 uncertainty_bound, allocation_inverse, thrust_max):
    """Motor forces f and the sliding variable s of one instant:

        s = q~ + Lambda x_b                                  (eq 19)
        a_r = nu_d_dot - Lambda x_b_dot                      (reference acceleration)
        tau^ = M^ a_r + C^(nu) nu                            (eq 20)
        K = F + eta,  F = bound (|M_a^ a_r| + |C^(nu) nu|)   (eq 31)
        tau = tau^ - K sat(s / phi)                          (eqs 21-22)
        f = sat_thrust_max(B^-1 tau)                         (eq 14)

    ``mass`` is the nominal M^ (rigid body plus added mass), ``added_mass``
    its hydrodynamic part, which with the drag is what the bound covers.
    """
    pose_error, pose_error_dot, velocity_error, nu_d_dot = body_frame_errors(
        state, pose_d, rate_d, acceleration_d)
    s = np.empty(6)
    tau = np.empty(6)
    for i in range(6):
        s[i] = velocity_error[i] + lam[i] * pose_error[i]
        reference_acceleration = nu_d_dot[i] - lam[i] * pose_error_dot[i]
        hydrodynamic_drag = drag[i] * abs(state[i]) * state[i]
        equivalent = mass[i] * reference_acceleration + hydrodynamic_drag
        bound = uncertainty_bound * (abs(added_mass[i] * reference_acceleration) + abs(hydrodynamic_drag))
        tau[i] = equivalent - (bound + eta[i]) * layer_switch(s[i], phi[i])
    forces = np.empty(6)
    for i in range(6):
        total = 0.0
        for j in range(6):
            total += allocation_inverse[i, j] * tau[j]
        forces[i] = min(max(total, -thrust_max), thrust_max)
    return forces, s
