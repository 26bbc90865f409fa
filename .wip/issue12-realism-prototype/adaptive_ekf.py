"""An adaptive, multi-rate extended Kalman filter for Subjugator that holds off the filter's twin.

Inputs: the commanded motor forces and the sensor outputs with their sample counters
(and the DVL's validity flag).  It reads none of the plant's true parameters; its
model is the nominal one the controller uses (``fmus/common/vehicle.py`` NOMINAL),
augmented with what the plant may do differently.

State (``names`` lists it):

    x = [ nu (u v w p q r) | eta (x y z roll pitch yaw) |            12, paper eq 2
          theta  (log hydrodynamic scales, ``scales``: one global on
                  added mass and drag, or drag and added mass of
                  u v w r separately) |                               s = exp(theta)
          c      (NED current north, east) |                        m/s
          b_g    (gyro biases p q r) |                              rad/s
          b_psi  (compass bias) |                                   rad
          b_tau  (generalised force biases, chosen DOFs) ]          N, N.m

Process model (paper eq 34 with the augmentation), per DOF i (M and D diagonal as
in paper eqs 10-11; nominal rigid-body mass m_i, nominal added mass a_i and drag d_i):

    (m_i + sa_i a_i) nu_dot_i = tau_i + b_tau,i - sd_i d_i |nu_r,i| nu_r,i + sa_i a_i nu_c_dot_i
                               - [C_RB(nu) nu + C_A(nu_r) nu_r]_i        (the last only if coriolis)
    nu_r = nu - [R' c ; 0],  nu_c_dot = [-omega x R' c ; 0]        (paper eq 7; Fossen 2011 eqs 8.157, 8.141)
    eta_dot = J(eta) nu                                             (paper eq 3)
    theta_dot = w_theta,  c_dot = -c / T_c + w_c (T_c = inf: random walk),  b_dot = w_b
    tau = B sat(f),  f optionally through the nominal first-order thruster lag      (paper eqs 12-14)

C_RB, C_A: Fossen 2011 eqs 3.46 and 6.43 with the diagonal nominal M_RB and sa * M_A.
Optional actuator noise: each motor's thrust uncertain by a fraction k, white with density
(k f_i)^2 T_f, mapped into the accelerations by M^-1 B (``thrust_uncertainty``).
w: white noise, spectral densities in :class:`AdaptiveEKFConfig` (units there).

Measurements (all linear in x, so H is exact; paper eq 35 plus the DVL):

    w_meas = w;  [p q r]_meas = omega + b_g;  z_meas = z;  [roll pitch]_meas = [phi theta];
    yaw_meas = psi + b_psi (residual wrapped to [-pi, pi));  DVL = [u v w] (body, over ground).

Each step h (the communication step):

1. prediction: the mean by one classical RK4 step of the model (as today's EKF);
   A = df/dx by complex-step differentiation of the same model function, exact to
   round-off (Squire & Trapp, SIAM Review 40(1), 1998; |x| is written x sgn(Re x));
   the covariance by the exact flow of P_dot = A P + P A' + G Q G' with A held over
   the step, P(h) = e^{Ah} P e^{A'h} + int_0^h e^{As} GQG' e^{A's} ds (Van Loan, IEEE
   TAC 23(3), 1978), summed as its Taylor series over sub-steps with ||L||_1 tau <= 1/2
   and cut below round-off: today's ``kalman_flow.lyapunov_flow`` algorithm in numpy.
2. update, only with the samples that are new this step (counter changed; DVL also
   valid): the discrete Kalman update in Joseph form, P+ = (I-KH)P(I-KH)' + KRK',
   which is the exact error covariance for any gain K, so that the rows of K of the
   "consider" states (Schmidt-Kalman: unobservable nuisance parameters such as the
   compass bias) can be zeroed without losing consistency; R the sensor variances.
   This is the exact solution of the measurement flow of
   eqs 36-38 held over the step (today's split); it never integrates the stiff Riccati
   term explicitly, so it is stable for any step and any sensor precision, and P
   stays symmetric positive definite.  The NIS r'S^-1 r of each update and its
   dimension are kept.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import basepath
from basepath import vehicle

DOF = vehicle.DOF
SERIES_RADIUS = 0.5            # ||L||_1 tau of one sub-step of the covariance flow (as today's)
ROUND_OFF = np.finfo(float).eps
COMPLEX_STEP = 1e-30           # complex-step h: no subtraction, so any tiny h is exact

#: Sensor groups and the states they measure (heave, gyro, depth, tilt, compass; dvl).
GROUP_STATES = {"heave": (2,), "gyro": (3, 4, 5), "depth": (8,), "tilt": (9, 10), "compass": (11,),
                "dvl": (0, 1, 2)}
#: Positions of each group in today's 8-vector of measurements [w p q r z roll pitch yaw].
GROUP_SLOTS = {"heave": (0,), "gyro": (1, 2, 3), "depth": (4,), "tilt": (5, 6), "compass": (7,)}


#: One log scale on every axis' added mass and drag (the paper's hydro_scale of Figs 8-9).
GLOBAL_SCALE = (("log_scale", "both", "uvwpqr"),)
#: Separate log scales of drag and added mass on the axes a DVL and the gyro observe
#: (u v w r); roll and pitch, barely excited, keep the nominal model.
SPLIT_SCALES = tuple((f"log_{what}_{d}", what, d) for what in ("drag", "added") for d in "uvwr")


@dataclass(frozen=True)
class AdaptiveEKFConfig:
    """Every choice of the filter, with its unit; defaults = the no-DVL adaptive filter."""

    # --- augmentation
    scales: tuple = (("log_scale", "both", "uvwpqr"),)
                                         # the log-scale states: (name, what, DOFs) with what =
                                         # "both" (added mass and drag), "drag" or "added";
                                         # default: one global scale (observable from heave
                                         # and yaw dynamics); see GLOBAL_SCALE, SPLIT_SCALES
    estimate_current: bool = False       # north/east NED current (observable only with the DVL)
    estimate_gyro_bias: bool = False     # gyro biases (observable: tilt and compass integrate the rates)
    estimate_compass_bias: bool = False  # compass bias (NOT observable without position fixes:
                                         # kept so that P carries its uncertainty honestly)
    force_bias_dofs: tuple = ()          # DOFs with a force-bias state, e.g. ("w", "q") for W-B, CG offset
    coriolis: bool = False               # include C_RB(nu) nu and C_A(nu_r) nu_r of the nominal masses
    thruster_time_constant: float = 0.0  # s; nominal first-order thruster lag (0: none, as the paper)
    # --- process noise: spectral densities of w
    process_noise: tuple = tuple(basepath.PROCESS_NOISE)   # m^2/s^3 (u v w), rad^2/s^3 (p q r)
    scale_walk: float = 0.0              # 1/s; 0: the scale of a given vehicle is a constant
    current_walk: float = 5e-5           # m^2/s^3; = 2 sigma^2 / T_c of a 0.05 m/s, 100 s Gauss-Markov
    current_time: float = math.inf       # s; T_c of the current model (inf: random walk, unknown mean)
    gyro_bias_walk: float = 1e-5         # rad/s/sqrt(s) (density is its square)
    compass_bias_walk: float = 1e-4      # rad/sqrt(s)
    force_bias_walk: float = 0.1         # N/sqrt(s) (N.m/sqrt(s) for p q r)
    thrust_uncertainty: float = 0.0      # 1; relative sigma of each motor's actual thrust against the
                                         # model (lag, dead zone, reverse asymmetry, wear), as white
                                         # force noise of density (k f_i)^2 T_f on each motor
    thrust_error_time: float = 0.2       # s; T_f, correlation time of that thrust error
    # --- sensors (the filter's R; defaults are the plant's sensors)
    noise_std: tuple = tuple(float(basepath.measurement.NOISE_STD[n])
                             for n in basepath.measurement.MEASURED_STATES)   # units of eq 35
    dvl_std: float = 0.01                # m/s per axis per ping
    # --- initial estimate and its uncertainty
    initial_state: tuple = (0.0,) * 12
    initial_std: tuple = tuple(basepath.INITIAL_STD)       # today's EKF: at rest at a known point
    scale_std: float | tuple = 1.0       # 1; prior sigma of each theta = ln s (1: s in 0.37-2.7 at 1 sigma)
    current_std: float = 0.2             # m/s; prior sigma of each current component
    gyro_bias_std: float = 0.01          # rad/s; prior sigma (a MEMS gyro's turn-on bias class)
    compass_bias_std: float = math.radians(1.0)   # rad; a calibrated compass
    force_bias_std: float = 10.0         # N (N.m); prior sigma of the force biases
    # --- robustness
    consider_states: tuple = ("compass_bias",)
                                         # states never corrected by a measurement (Schmidt
                                         # "consider" states): kept in P with their correlations,
                                         # for nuisance parameters that are unobservable, so
                                         # that model errors cannot leak into them
    innovation_gate: float = 0.0         # reject an update whose NIS exceeds this (0: never)


class AdaptiveEKF:
    """The filter.  ``step(forces, measurement, counters, dvl_velocity, dvl_valid, h)``."""

    def __init__(self, config: AdaptiveEKFConfig | None = None,
                 nominal: vehicle.VehicleParameters = basepath.NOMINAL) -> None:
        c = self.config = config or AdaptiveEKFConfig()
        self.thrust_max = float(nominal.thrust_max)
        self.allocation = vehicle.allocation_matrix(nominal)
        self.rigid = np.array([nominal.mass] * 3 + list(nominal.inertia), float)
        self.added = np.asarray(nominal.added_mass, float)
        self.drag = np.asarray(nominal.drag, float)
        # layout
        names: list[str] = list(basepath.STATE_NAMES)
        self.n_scale = len(c.scales)
        self.drag_map = np.zeros((6, self.n_scale))        # log s_drag = drag_map theta
        self.added_map = np.zeros((6, self.n_scale))       # log s_added = added_map theta
        for k, (name, what, dofs) in enumerate(c.scales):
            for d in dofs:
                if what in ("both", "drag"):
                    self.drag_map[DOF.index(d), k] = 1.0
                if what in ("both", "added"):
                    self.added_map[DOF.index(d), k] = 1.0
            names.append(name)
        names += ["current_north", "current_east"] if c.estimate_current else []
        names += ["gyro_bias_p", "gyro_bias_q", "gyro_bias_r"] if c.estimate_gyro_bias else []
        names += ["compass_bias"] if c.estimate_compass_bias else []
        self.force_dofs = [DOF.index(d) for d in c.force_bias_dofs]
        names += [f"force_bias_{DOF[i]}" for i in self.force_dofs]
        self.names = tuple(names)
        self.n = len(names)
        idx = {n: i for i, n in enumerate(names)}
        self.index = idx
        self.i_scale = slice(12, 12 + self.n_scale)
        self.i_current = [idx["current_north"], idx["current_east"]] if c.estimate_current else []
        self.i_gyro = [idx[f"gyro_bias_{a}"] for a in "pqr"] if c.estimate_gyro_bias else []
        self.i_compass = idx.get("compass_bias")
        self.i_force = [idx[f"force_bias_{DOF[i]}"] for i in self.force_dofs]
        self.i_consider = [idx[n] for n in c.consider_states if n in idx]
        # initial estimate and covariance
        x = np.zeros(self.n)
        x[:12] = c.initial_state
        std = np.zeros(self.n)
        std[:12] = c.initial_std
        std[self.i_scale] = np.broadcast_to(np.asarray(c.scale_std, float), (self.n_scale,))
        std[self.i_current] = c.current_std
        std[self.i_gyro] = c.gyro_bias_std
        if self.i_compass is not None:
            std[self.i_compass] = c.compass_bias_std
        std[self.i_force] = c.force_bias_std
        self.x = x
        self.P = np.diag(std ** 2)
        # process noise G Q G' (continuous, diagonal)
        q = np.zeros(self.n)
        q[:6] = c.process_noise
        q[self.i_scale] = c.scale_walk
        q[self.i_current] = c.current_walk
        q[self.i_gyro] = c.gyro_bias_walk ** 2
        if self.i_compass is not None:
            q[self.i_compass] = c.compass_bias_walk ** 2
        q[self.i_force] = c.force_bias_walk ** 2
        self.Q = np.diag(q)
        # measurement model: rows of H and variances per group
        sigma8 = np.asarray(c.noise_std, float)
        self.h_rows: dict[str, np.ndarray] = {}
        self.variance: dict[str, np.ndarray] = {}
        for group, states in GROUP_STATES.items():
            h = np.zeros((len(states), self.n))
            h[np.arange(len(states)), states] = 1.0
            if group == "gyro" and self.i_gyro:
                h[np.arange(3), self.i_gyro] = 1.0
            if group == "compass" and self.i_compass is not None:
                h[0, self.i_compass] = 1.0
            self.h_rows[group] = h
            self.variance[group] = (np.full(3, c.dvl_std ** 2) if group == "dvl"
                                    else sigma8[list(GROUP_SLOTS[group])] ** 2)
        self.seen: dict[str, int] | None = None
        self.thrust_filtered = np.zeros(6)
        self.nis_log: list[tuple[float, float, int]] = []    # (time, NIS, dimension)
        self.last_nis = (0.0, 0)
        self.rejected = 0
        self.time = 0.0

    # ------------------------------------------------------------- the model
    def derivative(self, x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """f(x, tau) of the process model; x may be (n,) or (n, k), real or complex."""
        c = self.config
        u, v, w, p, q, r = x[0], x[1], x[2], x[3], x[4], x[5]
        phi, theta, psi = x[9], x[10], x[11]
        cphi, sphi, cth, sth, cpsi, spsi = (np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta),
                                            np.cos(psi), np.sin(psi))
        # R of paper eq 4 (body to NED), element by element
        r11, r12, r13 = cpsi * cth, cpsi * sth * sphi - spsi * cphi, spsi * sphi + cpsi * cphi * sth
        r21, r22, r23 = spsi * cth, cpsi * cphi + sphi * sth * spsi, sth * spsi * cphi - cpsi * sphi
        r31, r32, r33 = -sth, cth * sphi, cth * cphi
        column = (6,) + (1,) * (x.ndim - 1)          # broadcast the per-DOF constants over a batch
        stack = np.array if x.ndim == 1 else np.stack  # (np.array is 5x faster on scalars)
        if self.n_scale:
            added = self.added.reshape(column) * np.exp(self.added_map @ x[self.i_scale])
            drag = self.drag.reshape(column) * np.exp(self.drag_map @ x[self.i_scale])
        else:
            added, drag = self.added.reshape(column), self.drag.reshape(column)
        mass = self.rigid.reshape(column) + added
        if self.i_current:
            cn, ce = x[self.i_current[0]], x[self.i_current[1]]
            vc = (r11 * cn + r21 * ce, r12 * cn + r22 * ce, r13 * cn + r23 * ce)   # R' [cn ce 0], eq 8.157
            vr = (u - vc[0], v - vc[1], w - vc[2])
        else:
            vr = (u, v, w)
        nu_r = stack([vr[0], vr[1], vr[2], p, q, r])
        force = tau.reshape(column) - drag * nu_r * nu_r * np.sign(nu_r.real)   # d |nu_r| nu_r, eqs 8, 11
        if self.i_current:                            # + s a nu_c_dot, nu_c_dot = -omega x v_c (eq 8.141)
            zero = 0.0 * p
            force = force + added * stack([r * vc[1] - q * vc[2], p * vc[2] - r * vc[0],
                                              q * vc[0] - p * vc[1], zero, zero, zero])
        for k, i in zip(self.i_force, self.force_dofs):
            force[i] = force[i] + x[k]
        if c.coriolis:
            m = self.rigid
            # C_RB(nu) nu for a diagonal M_RB: [m omega x v ; omega x (I omega)]   (Fossen 2011 eq 3.46)
            crb = stack([m[0] * (q * w - r * v), m[0] * (r * u - p * w), m[0] * (p * v - q * u),
                            (m[5] - m[4]) * q * r, (m[3] - m[5]) * r * p, (m[4] - m[3]) * p * q])
            # C_A(nu_r) nu_r for a diagonal s M_A: [omega x a ; v_r x a + omega x b]   (eq 6.43)
            a1, a2, a3 = added[0] * vr[0], added[1] * vr[1], added[2] * vr[2]
            b1, b2, b3 = added[3] * p, added[4] * q, added[5] * r
            ca = stack([q * a3 - r * a2, r * a1 - p * a3, p * a2 - q * a1,
                           vr[1] * a3 - vr[2] * a2 + q * b3 - r * b2,
                           vr[2] * a1 - vr[0] * a3 + r * b1 - p * b3,
                           vr[0] * a2 - vr[1] * a1 + p * b2 - q * b1])
            force = force - crb - ca
        out = np.zeros(x.shape, dtype=np.result_type(x, force))
        out[:6] = force / mass
        # paper eq 3: position rate R nu_1 and Euler-angle rates T nu_2 (eq 5)
        out[6] = r11 * u + r12 * v + r13 * w
        out[7] = r21 * u + r22 * v + r23 * w
        out[8] = r31 * u + r32 * v + r33 * w
        tth = sth / cth
        out[9] = p + (sphi * q + cphi * r) * tth
        out[10] = cphi * q - sphi * r
        out[11] = (sphi * q + cphi * r) / cth
        if self.i_current and math.isfinite(c.current_time):
            for k in self.i_current:                  # Gauss-Markov current model, c_dot = -c / T_c
                out[k] = -x[k] / c.current_time
        return out

    def jacobian(self, x: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A = df/dx by complex step, all columns in one batched call; also f(x) (the real part)."""
        batch = np.repeat(x[:, None], self.n, axis=1).astype(complex)
        batch[np.arange(self.n), np.arange(self.n)] += 1j * COMPLEX_STEP
        f = self.derivative(batch, tau)
        return f.imag / COMPLEX_STEP, f[:, 0].real

    # --------------------------------------------------------------- the flows
    @staticmethod
    def covariance_flow(a: np.ndarray, p: np.ndarray, q: np.ndarray, h: float) -> np.ndarray:
        """P(h) of P_dot = A P + P A' + Q, A and Q constant, exact to round-off (the Taylor
        series of the flow, Van Loan 1978; the algorithm of today's kalman_flow.lyapunov_flow)."""
        norm = 2.0 * np.max(np.sum(np.abs(a), axis=0))
        if not math.isfinite(norm):
            raise FloatingPointError("the Jacobian is not finite: the estimate has diverged")
        substeps = max(1, int(math.ceil(norm * h / SERIES_RADIUS)))
        tau = h / substeps
        theta = norm * tau
        terms, bound = 1, theta ** 2 / 2.0
        while bound > ROUND_OFF:
            terms += 1
            bound *= theta / (terms + 1)
        flowed = p
        for _ in range(substeps):
            product = a @ flowed
            term = tau * (product + product.T + q)
            total = flowed + term
            for k in range(2, terms + 1):
                product = a @ term
                term = (tau / k) * (product + product.T)
                total = total + term
            flowed = total
        return 0.5 * (flowed + flowed.T)

    def _tau(self, forces: np.ndarray, h: float) -> np.ndarray:
        applied = vehicle.saturate(np.asarray(forces, float), self.thrust_max)
        self.applied = applied
        lag = self.config.thruster_time_constant
        if lag > 0.0:   # exact step average of a first-order lag driven by a held command
            decay = math.exp(-h / lag)
            start = self.thrust_filtered
            mean = applied + (start - applied) * (lag / h) * (1.0 - decay)
            self.thrust_filtered = applied + (start - applied) * decay
            applied = mean
        return self.allocation @ applied

    def process_noise(self, applied: np.ndarray) -> np.ndarray:
        """G Q G': the constant densities plus the thrust-proportional actuator noise
        M^-1 B diag((k f)^2 T_f) B' M^-1 on the velocity rows."""
        c = self.config
        if c.thrust_uncertainty <= 0.0:
            return self.Q
        theta = self.x[self.i_scale]
        mass = self.rigid + self.added * np.exp(self.added_map @ theta) if self.n_scale else self.rigid + self.added
        g = self.allocation / mass[:, None]
        q = self.Q.copy()
        q[:6, :6] += (g * (c.thrust_uncertainty * applied) ** 2 * c.thrust_error_time) @ g.T
        return q

    def predict(self, forces: np.ndarray, h: float) -> None:
        tau = self._tau(forces, h)
        q = self.process_noise(self.applied)
        a, k1 = self.jacobian(self.x, tau)
        x = self.x
        f = self.derivative
        k2 = f(x + 0.5 * h * k1, tau)
        k3 = f(x + 0.5 * h * k2, tau)
        k4 = f(x + h * k3, tau)
        self.x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        self.P = self.covariance_flow(a, self.P, q, h)
        self._wrap()

    def _wrap(self) -> None:
        for i in (9, 11):
            self.x[i] = basepath.wrap_angle(float(self.x[i]))

    def update(self, groups: list[str], z_by_group: dict[str, np.ndarray]) -> None:
        if not groups:
            self.last_nis = (0.0, 0)
            return
        h = np.vstack([self.h_rows[g] for g in groups])
        z = np.concatenate([z_by_group[g] for g in groups])
        variance = np.concatenate([self.variance[g] for g in groups])
        residual = z - h @ self.x
        offset = 0
        for g in groups:                     # the heading residual wraps
            if g == "compass":
                residual[offset] = basepath.wrap_angle(float(residual[offset]))
            offset += len(GROUP_STATES[g])
        ph = self.P @ h.T
        s = h @ ph + np.diag(variance)
        s_inv_r = np.linalg.solve(s, residual)
        nis = float(residual @ s_inv_r)
        gate = self.config.innovation_gate
        self.last_nis = (nis, len(z))
        self.nis_log.append((self.time, nis, len(z)))
        if gate > 0.0 and nis > gate:
            self.rejected += 1
            return
        gain = np.linalg.solve(s, ph.T).T
        gain[self.i_consider] = 0.0          # consider states: P stays exact (Joseph form, any gain)
        self.x = self.x + gain @ residual
        joseph = np.eye(self.n) - gain @ h
        p = joseph @ self.P @ joseph.T + (gain * variance) @ gain.T
        self.P = 0.5 * (p + p.T)
        self._wrap()

    def step(self, forces: np.ndarray, measurement: np.ndarray, counters: dict,
             dvl_velocity: np.ndarray | None, dvl_valid: bool, h: float) -> None:
        """Predict over [t, t+h] with the commanded forces, then update with the new samples."""
        if self.seen is None:
            self.seen = dict(counters)
        self.predict(forces, h)
        self.time += h
        groups, values = [], {}
        for group, slots in GROUP_SLOTS.items():
            if counters.get(group, 0) != self.seen.get(group, 0):
                groups.append(group)
                values[group] = np.asarray(measurement, float)[list(slots)]
        if "dvl" in counters and counters["dvl"] != self.seen.get("dvl", 0) and dvl_valid:
            groups.append("dvl")
            values["dvl"] = np.asarray(dvl_velocity, float)
        self.seen = dict(counters)
        self.update(groups, values)

    # --------------------------------------------------------------- outputs
    @property
    def state(self) -> np.ndarray:
        """The 12 estimates of today's EKF, in its order."""
        return self.x[:12].copy()

    @property
    def sigma(self) -> np.ndarray:
        return np.sqrt(np.diag(self.P))

    def augmented(self) -> dict[str, tuple[float, float]]:
        """Each augmented state: (estimate, sigma)."""
        sig = self.sigma
        return {n: (float(self.x[i]), float(sig[i])) for i, n in enumerate(self.names) if i >= 12}

    def scales(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-axis estimates of the added-mass and drag scales (true over nominal)."""
        theta = self.x[self.i_scale]
        return np.exp(self.added_map @ theta), np.exp(self.drag_map @ theta)
