"""A plant written to the toolkit's minimal plant contract only (docs/interfaces.md, "The
minimal plant contract"): the six motor forces in, the twelve true states out, nothing else.
It imports pythonfmu, numpy and the standard library, nothing of the toolkit.

Another model structure than the toolkit's plant on purpose (Fossen 2011, "Handbook of
Marine Craft Hydrodynamics and Motion Control"):

* added mass as a full matrix: the diagonal of the contract's start values scaled by
  ``added_mass_factor``, plus the sway-yaw and heave-pitch couplings of a body with
  fore-aft asymmetry (Y_rdot = N_vdot, Z_qdot = M_wdot; section 6.3.1), which the
  toolkit's diagonal model lacks;
* damping linear plus quadratic, D(nu) nu = D_L nu + D_Q |nu| nu (eq 6.62), D_Q the contract's
  drag times ``quadratic_drag_factor`` and D_L = ``linear_drag_speed`` x D_Q (equal to the
  quadratic term at that speed);
* Coriolis-centripetal forces of the whole mass matrix in Kirchhoff form (Theorem 3.2,
  eq 3.46; C_A of eq 6.43), switched by ``coriolis``;
* restoring moments of a CG ``cg_below`` below the CB, W = B (eq 4.6);
* a constant NED current ``current_north``/``current_east``: damping and the added mass's
  Coriolis terms act on the relative velocity nu_r = nu - [R' v_c; 0] (eq 10.138, the
  current's own acceleration neglected);
* Euler-angle kinematics (eq 2.40), RK4 at 10 ms, heading wrapped to (-pi, pi].
"""
import math

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

STATE = ("u", "v", "w", "p", "q", "r", "x", "y", "z", "roll", "pitch", "yaw")
MOTORS = ("f_xL", "f_xR", "f_yT", "f_yB", "f_zF", "f_zB")
# The contract's start values (docs/interfaces.md, plant): mass and inertia, added mass, drag.
RIGID = (68.0388555, 68.0388555, 68.0388555, 26.650961999810786, 4.2038163163601325, 25.253734279279122)
ADDED = (15.398521178222138, 46.838101926020414, 46.838101926020414,
         5.544173081496785, 0.8745157214544935, 5.253509190379168)
DRAG = (206.14023287999999, 472.58179676999987, 500.98835285999996,
        6.322047693957656, 39.00052105383318, 36.7891513033581)
LENGTH, WIDTH, THRUST_MAX, GRAVITY = 1.3555979999999999, 0.73914, 107.0, 9.81
SUBSTEP = 0.01


def matvec(m, v):
    return [sum(a * b for a, b in zip(row, v)) for row in m]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def kirchhoff(mass, nu):
    """C(nu) nu of a symmetric mass matrix in Kirchhoff form (Fossen 2011, eq 3.46 / 6.43):
    [-(M11 v1 + M12 v2) x v2; -(M11 v1 + M12 v2) x v1 - (M21 v1 + M22 v2) x v2]."""
    m_nu = matvec(mass, nu)
    a = cross(m_nu[:3], nu[3:])
    b, c = cross(m_nu[:3], nu[:3]), cross(m_nu[3:], nu[3:])
    return [-a[0], -a[1], -a[2], -b[0] - c[0], -b[1] - c[1], -b[2] - c[2]]


def wrench(f):
    """The thruster map of docs/interfaces.md, sign by sign."""
    xl, xr, yt, yb, zf, zb = (max(-THRUST_MAX, min(THRUST_MAX, v)) for v in f)
    return [xl + xr, yt + yb, -(zf + zb), WIDTH / 2 * (yt - yb), LENGTH / 2 * (zf - zb), WIDTH / 2 * (xl - xr)]


class MinimalContractPlant(Fmi2Slave):
    author = "a third party"
    description = "6-DOF plant to the minimal plant contract: full added mass, linear+quadratic drag"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.added_mass_factor, self.quadratic_drag_factor = 1.15, 0.9
        self.linear_drag_speed, self.coupling, self.cg_below = 0.15, 0.1, 0.01
        self.coriolis = 1
        self.current_north = self.current_east = 0.0
        for name, text in (("added_mass_factor", "diagonal added mass / the contract's"),
                           ("quadratic_drag_factor", "quadratic drag / the contract's"),
                           ("linear_drag_speed", "speed (m/s, rad/s) at which linear = quadratic damping"),
                           ("coupling", "sway-yaw and heave-pitch added-mass coupling, fraction of sqrt(M_ii M_jj)"),
                           ("cg_below", "CG below CB, m"), ("current_north", "constant current north, m/s"),
                           ("current_east", "constant current east, m/s")):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed, description=text))
        self.register_variable(Integer("coriolis", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.fixed, description="1: Coriolis on, 0: off"))
        for name in MOTORS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input, description="motor force, N"))
        self.state = [0.0] * 12
        for name in STATE:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.output, initial="exact",
                                        description="true " + name))
        self.model = None

    def _build(self):
        added = np.diag(np.array(ADDED) * self.added_mass_factor)
        for i, j in ((1, 5), (2, 4)):          # Y_rdot = N_vdot, Z_qdot = M_wdot
            added[i, j] = added[j, i] = self.coupling * math.sqrt(added[i, i] * added[j, j])
        inverse = np.linalg.inv(np.diag(RIGID) + added)
        quadratic = [d * self.quadratic_drag_factor for d in DRAG]
        self.model = (inverse.tolist(), quadratic, [d * self.linear_drag_speed for d in quadratic],
                      np.diag(RIGID).tolist(), added.tolist())

    def derivative(self, s, tau):
        inverse, quadratic, linear, rigid, added = self.model
        nu = s[:6]
        phi, theta, psi = s[9], s[10], s[11]
        cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                  math.cos(psi), math.sin(psi))
        rotation = ((cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st),
                    (sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf),
                    (-st, ct * sf, ct * cf))
        cn, ce = self.current_north, self.current_east
        relative = [nu[k] - (rotation[0][k] * cn + rotation[1][k] * ce) for k in range(3)] + nu[3:]
        force = [tau[k] - linear[k] * relative[k] - quadratic[k] * abs(relative[k]) * relative[k] for k in range(6)]
        if self.coriolis:
            c = [a + b for a, b in zip(kirchhoff(rigid, nu), kirchhoff(added, relative))]
            force = [f - ck for f, ck in zip(force, c)]
        weight = RIGID[0] * GRAVITY     # restoring moments of z_g W (eq 4.6, W = B, r_g = (0, 0, z_g))
        force[3] -= self.cg_below * weight * ct * sf
        force[4] -= self.cg_below * weight * st
        nu_dot = matvec(inverse, force)
        u, v, w, p, q, r = nu
        eta_dot = [rotation[0][0] * u + rotation[0][1] * v + rotation[0][2] * w,
                   rotation[1][0] * u + rotation[1][1] * v + rotation[1][2] * w,
                   rotation[2][0] * u + rotation[2][1] * v + rotation[2][2] * w,
                   p + sf * st / ct * q + cf * st / ct * r, cf * q - sf * r, sf / ct * q + cf / ct * r]
        return nu_dot + eta_dot

    def do_step(self, current_time, step_size):
        if self.model is None:
            self._build()
        forces = [getattr(self, name) for name in MOTORS]
        if not all(math.isfinite(f) for f in forces):
            return False
        tau = wrench(forces)
        n = max(1, round(step_size / SUBSTEP))
        h = step_size / n
        s = self.state
        for _ in range(n):
            k1 = self.derivative(s, tau)
            k2 = self.derivative([a + h / 2 * b for a, b in zip(s, k1)], tau)
            k3 = self.derivative([a + h / 2 * b for a, b in zip(s, k2)], tau)
            k4 = self.derivative([a + h * b for a, b in zip(s, k3)], tau)
            s = [a + h / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(s, k1, k2, k3, k4)]
        s[11] = math.atan2(math.sin(s[11]), math.cos(s[11]))
        self.state = s
        for name, value in zip(STATE, s):
            setattr(self, name, float(value))
        return True
