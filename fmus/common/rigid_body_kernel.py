"""Kernel: the rigid-body equations of the paper, eqs 3-11, and the RK4 step.

This is the one place where Subjugator's motion is written down: the
kinematics of eqs 3-6 (NED world frame, zyx Euler angles), the dynamics of
eq 9 with the diagonal M and C of eqs 10-11 and a water current through the
relative velocity of eq 7, and the classical Runge-Kutta step that
integrates them.  The plant, the EKF's prediction and the controllers'
body-frame errors all call these functions.

A kernel module is plain Python on numpy and floats, written so that
Pythran can compile it ahead of time (the ``#pythran export`` lines give
the signatures; see fmus/common/compiled.py).  The build ships the compiled
twin in every FMU; where it cannot load (another platform, another Python),
this source runs instead and computes the same expressions.  Hence the
style: no classes, no f-strings, tuples of floats for the 3x3 matrices,
and the model's constants passed in as arrays.

The state is X = [u v w p q r  x y z phi theta psi] (eqs 2 and 6): body
velocity nu first, then the NED pose eta.
"""
import math

import numpy as np

#: |cos(theta)| below which T (eq 5) is treated as singular (pitch within
#: about 0.57 deg of +-90 deg).  The kernel raises ArithmeticError there;
#: fmus/common/kinematics.py presents it as KinematicSingularity.
COS_PITCH_MIN = 1e-2

TWO_PI = 2.0 * math.pi
LARGEST = 1.7976931348623157e308    # np.finfo(float).max


def finite_length(values):
    """len(values), once every value is finite: NaN or +-inf raises ValueError.  The
    per-step kernels check their FMU's inputs so (SubjugatorSlave.kernel_checks_real_inputs);
    the callers compute with the length, for Pythran would drop an unused call, its
    raise with it (docs/kernels.md)."""
    for value in values:
        if not abs(value) <= LARGEST:
            raise ValueError("an input is not finite")
    return len(values)


#pythran export wrap_angle(float)
def wrap_angle(angle):
    """The angle mapped to [-pi, pi): (a + pi) mod 2 pi - pi.

    For a the float just below -pi, (a + pi) is a tiny negative number
    whose remainder rounds up to exactly 2 pi, which would give +pi: that
    one case is mapped to -pi.
    """
    shifted = (angle + math.pi) % TWO_PI
    if shifted >= TWO_PI:
        shifted = 0.0
    return shifted - math.pi


#pythran export rotation_rows(float, float, float)
def rotation_rows(phi, theta, psi):
    """R123 of eq 4, body to NED (zyx convention), as three rows."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    return ((cpsi * cth, cpsi * sth * sphi - spsi * cphi, spsi * sphi + cpsi * cphi * sth),
            (spsi * cth, cpsi * cphi + sphi * sth * spsi, sth * spsi * cphi - cpsi * sphi),
            (-sth, cth * sphi, cth * cphi))


def cos_pitch(theta):
    """cos(theta), refused with ArithmeticError near pitch +-90 deg, where T
    (eq 5) divides by it.  (It returns the cosine so that its callers use the
    result: Pythran drops a call whose result is unused, raise and all.)"""
    cth = math.cos(theta)
    if abs(cth) < COS_PITCH_MIN:
        margin = 90.0 - math.degrees(math.acos(COS_PITCH_MIN))
        raise ArithmeticError("pitch = %.3f deg is within %.2f deg of +-90 deg, where the "
                              "Euler-angle rate map T (eq 5) is singular"
                              % (math.degrees(theta), margin))
    return cth


#pythran export euler_rate_rows(float, float)
def euler_rate_rows(phi, theta):
    """T of eq 5, body rates [p q r] to Euler-angle rates, as three rows;
    ArithmeticError near pitch +-90 deg, where T divides by cos(theta) ~ 0."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = cos_pitch(theta), math.sin(theta)
    tth = sth / cth
    return ((1.0, sphi * tth, cphi * tth),
            (0.0, cphi, -sphi),
            (0.0, sphi / cth, cphi / cth))


#pythran export euler_rate_inverse_rows(float, float)
def euler_rate_inverse_rows(phi, theta):
    """T^-1 (inverse of eq 5), Euler-angle rates to body rates; regular everywhere."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    return ((1.0, 0.0, -sth),
            (0.0, cphi, sphi * cth),
            (0.0, -sphi, cphi * cth))


#pythran export euler_rate_inverse_dot_rows(float, float, float, float)
def euler_rate_inverse_dot_rows(phi, theta, phi_dot, theta_dot):
    """d/dt T^-1(phi, theta), by the chain rule (the SMC's reference rate needs it)."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    return ((0.0, 0.0, -cth * theta_dot),
            (0.0, -sphi * phi_dot, cphi * cth * phi_dot - sphi * sth * theta_dot),
            (0.0, -cphi * phi_dot, -sphi * cth * phi_dot - cphi * sth * theta_dot))


def matvec3(m, a, b, c):
    """m @ [a b c] for a 3x3 matrix given as rows."""
    return (m[0][0] * a + m[0][1] * b + m[0][2] * c,
            m[1][0] * a + m[1][1] * b + m[1][2] * c,
            m[2][0] * a + m[2][1] * b + m[2][2] * c)


def transposed_matvec3(m, a, b, c):
    """m' @ [a b c] for a 3x3 matrix given as rows."""
    return (m[0][0] * a + m[1][0] * b + m[2][0] * c,
            m[0][1] * a + m[1][1] * b + m[2][1] * c,
            m[0][2] * a + m[1][2] * b + m[2][2] * c)


def pose_rate_into(rotation, euler, nu, out):
    """Eq 3 into out[6:12]: eta_dot = diag(R123, T) nu, R123 and T given as rows."""
    out[6], out[7], out[8] = matvec3(rotation, nu[0], nu[1], nu[2])
    out[9], out[10], out[11] = matvec3(euler, nu[3], nu[4], nu[5])


#pythran export pose_rate(float[:], float[:])
def pose_rate(eta, nu):
    """Eq 3: eta_dot = diag(R123, T) nu."""
    rates = np.empty(12)
    pose_rate_into(rotation_rows(eta[3], eta[4], eta[5]), euler_rate_rows(eta[3], eta[4]), nu, rates)
    return rates[6:].copy()


def body_acceleration_into(state, rotation, tau, drag, inverse_mass, added_mass, current_ned, out):
    """nu_dot of eq 9 into out[0:6], R123 of the state's angles given as rows (see
    :func:`body_acceleration`); each component is the same expression of scalars."""
    cu, cv, cw = transposed_matvec3(rotation, current_ned[0], current_ned[1], current_ned[2])
    p, q, r = state[3], state[4], state[5]
    relative = (state[0] - cu, state[1] - cv, state[2] - cw, p, q, r)
    current_rate = (-(q * cw - r * cv), -(r * cu - p * cw), -(p * cv - q * cu),   # -omega x v_c
                    0.0, 0.0, 0.0)
    for i in range(6):
        nu_r = relative[i]
        out[i] = (tau[i] - drag[i] * abs(nu_r) * nu_r + added_mass[i] * current_rate[i]) * inverse_mass[i]


#pythran export body_acceleration(float[:], float[:], float[:], float[:], float[:], float[:])
def body_acceleration(state, tau, drag, inverse_mass, added_mass, current_ned):
    """nu_dot from eq 9, M nu_dot + C(nu_r) nu_r = tau, M and C diagonal (eqs 10-11).

    The drag acts on the velocity relative to the water, nu_r = nu - [v_c; 0]
    with the current v_c (constant in NED) seen in the body frame, and the
    added mass on the relative acceleration (eq 7): seen from the rotating
    body the current changes as d v_c / dt = -omega x v_c.  With no current
    both corrections are exact zeros.
    """
    acceleration = np.empty(6)
    body_acceleration_into(state, rotation_rows(state[9], state[10], state[11]), tau, drag,
                           inverse_mass, added_mass, current_ned, acceleration)
    return acceleration


def state_derivative_into(state, tau, drag, inverse_mass, added_mass, current_ned, out):
    """X_dot = [nu_dot ; eta_dot] (eqs 9 and 3) into out, R123 computed once for both."""
    rotation = rotation_rows(state[9], state[10], state[11])
    body_acceleration_into(state, rotation, tau, drag, inverse_mass, added_mass, current_ned, out)
    pose_rate_into(rotation, euler_rate_rows(state[9], state[10]), state, out)


#pythran export state_derivative(float[:], float[:], float[:], float[:], float[:], float[:])
def state_derivative(state, tau, drag, inverse_mass, added_mass, current_ned):
    """X_dot = [nu_dot ; eta_dot], eqs 9 and 3."""
    derivative = np.empty(12)
    state_derivative_into(state, tau, drag, inverse_mass, added_mass, current_ned, derivative)
    return derivative


def rk4_stage_into(x, slopes, k, dt, stage):
    """The point at which the classical RK4 step from x evaluates its slope k (0..3):
    x, x + dt/2 k1, x + dt/2 k2, x + dt k3, into ``stage`` (slopes: k1..k4 as rows).
    Shared by every RK4 of the kernels (this one and plant_effects_kernel.effects_rk4)."""
    if k == 0:
        stage[:] = x
    else:
        weight = dt if k == 3 else 0.5 * dt
        for i in range(x.shape[0]):
            stage[i] = x[i] + weight * slopes[k - 1, i]


def rk4_combine_into(x, slopes, dt):
    """x + dt/6 (k1 + 2 k2 + 2 k3 + k4), in place: the end of the classical RK4 step."""
    sixth = dt / 6.0
    for i in range(x.shape[0]):
        x[i] = x[i] + sixth * (slopes[0, i] + 2.0 * slopes[1, i] + 2.0 * slopes[2, i] + slopes[3, i])


#pythran export rk4_steps(float[:], float[:], float, int, float[:], float[:], float[:], float[:])
def rk4_steps(state, tau, dt, steps, drag, inverse_mass, added_mass, current_ned):
    """``steps`` classical fourth-order Runge-Kutta steps of size dt of eqs 3 and 9,
    with tau held (zero-order hold over the communication step).  The stages are
    written in place (no array per stage: the step is two dozen small allocations
    cheaper), by one call site of the derivative in a loop over the four slopes (a
    literal range(4) would be unrolled into four, each compiled on its own)."""
    x = state.copy()
    slopes = np.empty((4, x.shape[0]))                   # k1 .. k4
    stage = np.empty(x.shape[0])
    for _ in range(steps):
        for k in range(slopes.shape[0]):
            rk4_stage_into(x, slopes, k, dt, stage)
            state_derivative_into(stage, tau, drag, inverse_mass, added_mass, current_ned, slopes[k])
        rk4_combine_into(x, slopes, dt)
    return x


#pythran export pose_rate_jacobian(float[:], float[:])
def pose_rate_jacobian(eta, nu):
    """d(eta_dot)/d(eta) of eq 3, analytic (part of the EKF's A, eq 39).

    Columns 0-2 are zero (the map does not depend on position); the angle
    columns come from differentiating R123 and T element by element.
    """
    phi, theta, psi = eta[3], eta[4], eta[5]
    u, v, w, q, r = nu[0], nu[1], nu[2], nu[4], nu[5]     # p enters T with constant coefficients
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = cos_pitch(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    tth = sth / cth
    sec2 = 1.0 / cth ** 2

    # Position rate R123 [u v w], differentiated with respect to phi, theta, psi.
    dr_dphi = ((0.0, cpsi * sth * cphi + spsi * sphi, spsi * cphi - cpsi * sphi * sth),
               (0.0, -cpsi * sphi + cphi * sth * spsi, -sth * spsi * sphi - cpsi * cphi),
               (0.0, cth * cphi, -cth * sphi))
    dr_dtheta = ((-cpsi * sth, cpsi * cth * sphi, cpsi * cphi * cth),
                 (-spsi * sth, sphi * cth * spsi, cth * spsi * cphi),
                 (-cth, -sth * sphi, -sth * cphi))
    dr_dpsi = ((-spsi * cth, -spsi * sth * sphi - cpsi * cphi, cpsi * sphi - spsi * cphi * sth),
               (cpsi * cth, -spsi * cphi + sphi * sth * cpsi, sth * cpsi * cphi + spsi * sphi),
               (0.0, 0.0, 0.0))
    jacobian = np.zeros((6, 6))
    jacobian[:3, 3] = matvec3(dr_dphi, u, v, w)
    jacobian[:3, 4] = matvec3(dr_dtheta, u, v, w)
    jacobian[:3, 5] = matvec3(dr_dpsi, u, v, w)
    # Euler-angle rates T [p q r] (eq 5), differentiated with respect to phi and theta.
    jacobian[3, 3] = q * cphi * tth - r * sphi * tth
    jacobian[3, 4] = (q * sphi + r * cphi) * sec2
    jacobian[4, 3] = -q * sphi - r * cphi
    jacobian[5, 3] = (q * cphi - r * sphi) / cth
    jacobian[5, 4] = (q * sphi + r * cphi) * sth * sec2
    return jacobian


#pythran export state_jacobian(float[:], float[:], float[:])
def state_jacobian(state, drag, inverse_mass):
    """A = dX_dot/dX of eqs 3 and 9 without a current (the EKF's eq 39).

    Drag: d(-d_i |nu_i| nu_i / M_i)/d nu_i = -2 d_i |nu_i| / M_i on the
    diagonal; kinematics: R123 and T map the velocities, and their
    derivatives with respect to the angles act on the pose.
    """
    a = np.zeros((12, 12))
    for i in range(6):
        a[i, i] = -2.0 * drag[i] * abs(state[i]) * inverse_mass[i]
    rotation = rotation_rows(state[9], state[10], state[11])
    euler = euler_rate_rows(state[9], state[10])
    for i in range(3):
        for j in range(3):
            a[6 + i, j] = rotation[i][j]
            a[9 + i, 3 + j] = euler[i][j]
    a[6:, 6:] = pose_rate_jacobian(state[6:], state[:6])
    return a
