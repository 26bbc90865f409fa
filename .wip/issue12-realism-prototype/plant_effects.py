"""A Subjugator plant that can differ from the estimator's model: every effect a parameter, all OFF.

With the defaults (:class:`PlantEffects()`), :class:`EffectsPlant` is today's plant
(``fmus/plant/plant.py`` of the copied project): the same kernel RK4 at the same
step, the same saturation, the same PCG64 stream and the same eight noise draws
per published sample (``verify_plant_bitexact.py`` proves it bit for bit over
300 s).  Each effect below is switched on by its own parameter.

Equations of motion, body frame at the origin CO (Fossen 2011, *Handbook of Marine
Craft Hydrodynamics and Motion Control*; paper eqs 3-15 where it already has them):

    M_RB nu_dot + C_RB(nu) nu + M_A nu_r_dot + C_A(nu_r) nu_r + D_L nu_r + D_Q(nu_r) nu_r
        + g(eta) = tau_thr + tau_dist                          (Fossen 2011 section 8.3, the
                                                                 relative-velocity form; paper
                                                                 eq 9 when C = g = D_L = 0)
    nu_r = nu - [R(Theta)' v_c ; 0]                              (Fossen 2011 eq 8.157; paper eq 7)
    nu_c_dot = [-omega x R' v_c ; 0]  (v_c constant in NED)      (Fossen 2011 eq 8.141)
    M_RB = [[m I, -m S(r_g)], [m S(r_g), I_o]]                   (Fossen 2011 eq 3.44)
    C(nu) nu = [omega x a ; v x a + omega x b], [a; b] = M nu     (Fossen 2011 eq 3.46 for M_RB,
                                                                 eq 6.43 for M_A with nu_r)
    g(eta)                                                       (Fossen 2011 eq 4.6, CB at CO)
    D_L = diag(linear_damping)                                   (Fossen 2011 eq 6.62)
    D_Q(nu_r) nu_r = d_i |nu_r,i| nu_r,i                          (paper eqs 8, 11)
    eta_dot = J(eta) nu                                          (paper eq 3, kernel pose_rate)

Ocean current (Fossen 2011 section 8.3): a constant NED vector plus, on the north
and east components, a first-order Gauss-Markov process  c_dot = -c / T_c + w,
stationary standard deviation sigma_c, integrated exactly at each step:
c+ = e^{-h/T_c} c + sigma_c sqrt(1 - e^{-2h/T_c}) n.  It is held over a step.

Thrusters: command -> +-107 N saturation (paper IV.B, as today) -> dead zone
(|f| < deadband gives 0) -> reverse thrust times ``reverse_thrust_ratio`` -> first-order
lag f_dot = (f_target - f) / T_thr (the low-order thruster model discussed by
Yoerger, Cooke & Slotine, IEEE J. Oceanic Eng. 15(3), 1990), integrated inside RK4.

Sensors (paper eq 35 plus a DVL), grouped, each group with its own period, dropout
probability and sample counter (incremented on every new sample; outputs hold the last
sample in between, as a sample-and-hold FMU output would):

    heave    w                         (today's differentiated-depth heave rate)
    gyro     p q r  + b_g              (b_g: initial N(0, s0^2) + random walk)
    depth    z
    tilt     roll pitch
    compass  yaw + b_psi               (b_psi: initial N(0, s0^2) + random walk)
    dvl      [u v w] over ground, body frame, bottom lock, with a validity flag

Random streams: the eight classic noises use PCG64(seed), drawn at every publish
exactly as today whether or not a group samples, so switching an effect on never
changes the other draws; each effect has its own stream PCG64(SeedSequence([seed, k])).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

import basepath
from basepath import measurement, rigid_body, vehicle

#: Standard gravity, m/s^2 (W = m g, Fossen 2011 eq 4.1).
GRAVITY = 9.81

#: Measurement groups: the positions of each in today's 8-vector [w p q r z roll pitch yaw].
GROUPS = {"heave": (0,), "gyro": (1, 2, 3), "depth": (4,), "tilt": (5, 6), "compass": (7,)}
GROUP_NAMES = tuple(GROUPS) + ("dvl",)
MEASURED_ANGLES = tuple(int(i) for i in measurement.ANGLE_MEASUREMENTS)
ROLL, YAW = 9, 11

#: Seed offsets k of the effect streams PCG64(SeedSequence([seed, k])).
STREAM = {"current": 1, "force": 2, "bias": 3, "dropout": 4, "dvl_noise": 5, "dvl_lock": 6}


def _six(value=0.0):
    return field(default_factory=lambda: (float(value),) * 6)


@dataclass(frozen=True)
class PlantEffects:
    """Everything in which the plant may differ from the paper's plant.  Defaults: all off."""

    # --- hydrodynamics (paper eq 8 coefficients and Fossen's extra terms)
    hydro_scale: float = 1.0                 # 1; added mass and drag over nominal, all axes (Figs 8-9, today's)
    added_mass_scale: tuple = _six(1.0)      # 1; per-axis factor on top of hydro_scale (u v w p q r)
    drag_scale: tuple = _six(1.0)            # 1; per-axis factor on the quadratic drag, on top of hydro_scale
    linear_damping: tuple = _six(0.0)        # N.s/m (u v w), N.m.s/rad (p q r); D_L, Fossen 2011 eq 6.62
    coriolis: bool = False                   # C_RB(nu) nu (eq 3.46) and C_A(nu_r) nu_r (eq 6.43)
    buoyancy_ratio: float = 1.0              # 1; B / W. !=1 gives the (W - B) terms of g(eta), eq 4.6
    cg_offset: tuple = (0.0, 0.0, 0.0)       # m; r_g of CG from CO (CB at CO): M_RB (eq 3.44), C_RB, g(eta)
    # --- ocean current (Fossen 2011 section 8.3)
    current_ned: tuple = (0.0, 0.0, 0.0)     # m/s; constant part, NED
    current_gm_std: float = 0.0              # m/s; stationary sigma of the Gauss-Markov part (north, east each)
    current_gm_time: float = 100.0           # s; its correlation time T_c = 1/mu
    # --- thrusters
    thruster_time_constant: float = 0.0      # s; first-order lag, 0 = instantaneous (today)
    thruster_deadband: float = 0.0           # N; |f| below it gives no thrust
    reverse_thrust_ratio: float = 1.0        # 1; reverse thrust / forward thrust for the same command
    # --- process noise: white force/moment disturbance, held over each step
    force_noise_density: tuple = _six(0.0)   # N^2.s (u v w), (N.m)^2.s (p q r); per-step sigma sqrt(S/h)
    # --- sensors
    noise_std: tuple = tuple(float(measurement.NOISE_STD[n]) for n in measurement.MEASURED_STATES)
    sensor_period: dict = field(default_factory=dict)    # group -> s; missing or 0: a sample every step
    sensor_dropout: dict = field(default_factory=dict)   # group -> probability that a due sample is lost
    gyro_bias_std: float = 0.0               # rad/s; sigma of each axis' turn-on bias
    gyro_bias_walk: float = 0.0              # rad/s/sqrt(s); bias random walk
    compass_bias_std: float = 0.0            # rad; sigma of the turn-on heading bias
    compass_bias_walk: float = 0.0           # rad/sqrt(s)
    dvl: bool = False                        # a bottom-lock DVL is fitted
    dvl_period: float = 0.2                  # s; 5 Hz ping rate (Nortek DVL1000: internal trigger 1-8 Hz)
    dvl_std: float = 0.01                    # m/s per axis per ping (single-ping precision class of a
                                             # 600 kHz-1 MHz DVL, e.g. Teledyne Pathfinder / Nortek DVL1000)
    dvl_lock_loss_rate: float = 0.0          # 1/s; Poisson rate of losing bottom lock
    dvl_outage_mean: float = 2.0             # s; mean duration of a lock outage
    # --- run
    seed: int = 0
    initial_state: tuple = (0.0,) * 12
    max_step: float = 0.01                   # s; largest internal RK4 step (today's)

    def needs_full_model(self) -> bool:
        """True when a term outside the paper's kernel (eqs 3, 7-11) is on."""
        return (self.coriolis or self.buoyancy_ratio != 1.0 or any(self.cg_offset)
                or any(self.linear_damping) or self.thruster_time_constant > 0.0)


def skew(a) -> np.ndarray:
    """S(a), a x b = S(a) b (Fossen 2011 eq 2.10)."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def cross(a, b) -> np.ndarray:
    """a x b of two 3-vectors (np.cross costs 50 us on 3-vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def coriolis_times_velocity(mass: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """C(nu) nu for the skew-symmetric parametrisation of C from M (Fossen 2011 eq 3.46 for
    M_RB, eq 6.43 for M_A):  C = [[0, -S(a)], [-S(a), -S(b)]], [a; b] = M nu, so that
    C nu = [omega x a ; v x a + omega x b]."""
    ab = mass @ nu
    a, b = ab[:3], ab[3:]
    v, w = nu[:3], nu[3:]
    return np.concatenate((cross(w, a), cross(v, a) + cross(w, b)))


def restoring(phi: float, theta: float, weight: float, buoyancy: float, r_g) -> np.ndarray:
    """g(eta) of a submerged body with CB at CO (Fossen 2011 eq 4.6, r_b = 0)."""
    s_th, c_th = math.sin(theta), math.cos(theta)
    s_ph, c_ph = math.sin(phi), math.cos(phi)
    xg, yg, zg = r_g[0] * weight, r_g[1] * weight, r_g[2] * weight
    wb = weight - buoyancy
    return np.array([wb * s_th, -wb * c_th * s_ph, -wb * c_th * c_ph,
                     -yg * c_th * c_ph + zg * c_th * s_ph,
                     zg * s_th + xg * c_th * c_ph,
                     -xg * c_th * s_ph - yg * s_th])


class EffectsPlant:
    """The true vehicle with effects: commanded motor forces in; truth, sensors and flags out.

    Call :meth:`step(forces, h)`; read :attr:`state` (12, today's order), :attr:`measurement`
    (today's 8-vector, sample-and-hold), :attr:`dvl_velocity` (3, body, m/s),
    :attr:`dvl_valid`, :attr:`counters` (samples per group), and the truth of every
    augmented quantity (:meth:`truth`).
    """

    def __init__(self, effects: PlantEffects | None = None,
                 nominal: vehicle.VehicleParameters = basepath.NOMINAL) -> None:
        e = self.effects = effects or PlantEffects()
        params = nominal.scaled(e.hydro_scale)
        if any(s != 1.0 for s in e.added_mass_scale) or any(s != 1.0 for s in e.drag_scale):
            params = replace(params,
                             added_mass=tuple(a * s for a, s in zip(params.added_mass, e.added_mass_scale)),
                             drag=tuple(d * s for d, s in zip(params.drag, e.drag_scale)))
        self.params = params
        self.current = np.array(e.current_ned, dtype=float)   # NED, read by the kernel in place
        self.dynamics = vehicle.VehicleDynamics(params, current_ned=self.current)
        self.current = self.dynamics.current_ned               # the very array the kernel reads
        self.thrust_max = nominal.thrust_max
        self.noise = np.array(e.noise_std, dtype=float)
        self.full = e.needs_full_model()
        self._build_full_model(nominal)
        # random streams
        self.rng = np.random.Generator(np.random.PCG64(e.seed))
        self.streams = {k: np.random.Generator(np.random.PCG64(np.random.SeedSequence([e.seed, v])))
                        for k, v in STREAM.items()}
        self.current_gm = np.zeros(2)
        if e.current_gm_std > 0.0:
            self.current_gm = e.current_gm_std * self.streams["current"].standard_normal(2)
            self.current[:2] = np.array(e.current_ned[:2], float) + self.current_gm
        self.gyro_bias = np.zeros(3)
        self.compass_bias = 0.0
        if e.gyro_bias_std > 0.0:
            self.gyro_bias = e.gyro_bias_std * self.streams["bias"].standard_normal(3)
        if e.compass_bias_std > 0.0:
            self.compass_bias = float(e.compass_bias_std * self.streams["bias"].standard_normal())
        self.biased = e.gyro_bias_std > 0 or e.gyro_bias_walk > 0 or e.compass_bias_std > 0 \
            or e.compass_bias_walk > 0
        self.state = np.array(e.initial_state, dtype=float)
        self.thrust = np.zeros(6)                  # actual thrust of each motor (lag state)
        self.applied = np.zeros(6)
        self.tau_disturbance = np.zeros(6)
        self.time = 0.0
        # sensors: sample-and-hold outputs, counters, due times
        self.counters = {g: 0 for g in GROUP_NAMES}
        self.period = {g: float(e.sensor_period.get(g, 0.0)) for g in GROUPS}
        self.period["dvl"] = float(e.dvl_period)
        self.next_due = {g: self.period[g] for g in GROUP_NAMES}
        self.dvl_velocity = np.zeros(3)
        self.dvl_valid = False
        self.dvl_locked = True
        self.measurement = None
        self._publish(initial=True)

    # ------------------------------------------------------------------ model
    def _build_full_model(self, nominal) -> None:
        e, p = self.effects, self.params
        m = nominal.mass
        r_g = np.array(e.cg_offset, dtype=float)
        m_rb = np.zeros((6, 6))                             # Fossen 2011 eq 3.44, I_o about CO
        m_rb[:3, :3] = m * np.eye(3)
        m_rb[:3, 3:] = -m * skew(r_g)
        m_rb[3:, :3] = m * skew(r_g)
        m_rb[3:, 3:] = np.diag(nominal.inertia)
        self.m_rb = m_rb
        self.m_a = np.diag(np.asarray(p.added_mass, float))
        self.mass_inverse = np.linalg.inv(m_rb + self.m_a)
        self.added = np.asarray(p.added_mass, float)
        self.drag = np.asarray(p.drag, float)
        self.linear = np.asarray(e.linear_damping, float)
        self.weight = m * GRAVITY
        self.buoyancy = e.buoyancy_ratio * self.weight
        self.r_g = r_g
        self.restoring_on = e.buoyancy_ratio != 1.0 or bool(np.any(r_g))
        self.allocation = self.dynamics.allocation

    def thrust_target(self, applied: np.ndarray) -> np.ndarray:
        """Dead zone and weaker reverse thrust on the saturated command (no-ops by default)."""
        e = self.effects
        target = applied
        if e.thruster_deadband > 0.0:
            target = np.where(np.abs(target) < e.thruster_deadband, 0.0, target)
        if e.reverse_thrust_ratio != 1.0:
            target = np.where(target < 0.0, e.reverse_thrust_ratio * target, target)
        return target

    def full_derivative(self, x: np.ndarray, target: np.ndarray) -> np.ndarray:
        """d/dt [nu, eta, f] of the module docstring's equations (f only with a thruster lag)."""
        nu, eta = x[:6], x[6:12]
        lag = self.effects.thruster_time_constant
        thrust = x[12:18] if lag > 0.0 else target
        tau = self.allocation @ thrust + self.tau_disturbance
        rows = rigid_body.rotation_rows(eta[3], eta[4], eta[5])
        rotation = np.array(rows)
        v_c = rotation.T @ self.current                                   # eq 8.157
        omega = nu[3:]
        nu_r = nu.copy()
        nu_r[:3] -= v_c
        nu_c_dot = np.zeros(6)
        nu_c_dot[:3] = -cross(omega, v_c)                                 # eq 8.141
        force = tau - self.drag * np.abs(nu_r) * nu_r - self.linear * nu_r + self.m_a @ nu_c_dot
        if self.effects.coriolis:
            force -= coriolis_times_velocity(self.m_rb, nu)               # eq 3.46
            force -= coriolis_times_velocity(self.m_a, nu_r)              # eq 6.43
        if self.restoring_on:
            force -= restoring(eta[3], eta[4], self.weight, self.buoyancy, self.r_g)   # eq 4.6
        out = np.empty_like(x)
        out[:6] = self.mass_inverse @ force
        out[6:12] = rigid_body.pose_rate(np.ascontiguousarray(eta), np.ascontiguousarray(nu))
        if lag > 0.0:
            out[12:18] = (target - thrust) / lag
        return out

    def _rk4_full(self, target: np.ndarray, dt: float, steps: int) -> None:
        lag = self.effects.thruster_time_constant > 0.0
        x = np.concatenate((self.state, self.thrust)) if lag else self.state.copy()
        f = self.full_derivative
        for _ in range(steps):
            k1 = f(x, target)
            k2 = f(x + 0.5 * dt * k1, target)
            k3 = f(x + 0.5 * dt * k2, target)
            k4 = f(x + dt * k3, target)
            x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        self.state = x[:12].copy()
        if lag:
            self.thrust = x[12:18].copy()
        else:
            self.thrust = target

    # ------------------------------------------------------------------- step
    def step(self, forces: np.ndarray, step_size: float) -> None:
        """Advance from t to t + step_size with the commanded motor forces held (ZOH)."""
        e = self.effects
        self.applied = vehicle.saturate(np.asarray(forces, dtype=float), self.thrust_max)
        target = self.thrust_target(self.applied)
        if any(e.force_noise_density):
            density = np.asarray(e.force_noise_density, float)
            self.tau_disturbance = np.sqrt(density / step_size) * self.streams["force"].standard_normal(6)
        substeps = max(1, math.ceil(step_size / e.max_step - 1e-9))
        if self.full:
            self._rk4_full(target, step_size / substeps, substeps)
            state = self.state
        else:
            tau = self.dynamics.thrust_to_tau(target)
            if any(e.force_noise_density):
                tau = tau + self.tau_disturbance
            state = self.dynamics.rk4(self.state, tau, step_size / substeps, substeps)
            self.thrust = target
        if not math.isfinite(state.sum()) and not np.all(np.isfinite(state)):
            name = basepath.STATE_NAMES[int(np.argmin(np.isfinite(state)))]
            raise FloatingPointError(f"state {name} became non-finite: the model diverged")
        state[ROLL] = rigid_body.wrap_angle(float(state[ROLL]))
        state[YAW] = rigid_body.wrap_angle(float(state[YAW]))
        self.state = state
        self.time += step_size
        self._advance_environment(step_size)
        self._publish()

    def _advance_environment(self, h: float) -> None:
        """Current (Gauss-Markov, exact discretisation) and sensor biases (random walks)."""
        e = self.effects
        if e.current_gm_std > 0.0:
            a = math.exp(-h / e.current_gm_time)
            self.current_gm = a * self.current_gm + e.current_gm_std * math.sqrt(1.0 - a * a) \
                * self.streams["current"].standard_normal(2)
            self.current[:2] = np.array(e.current_ned[:2], float) + self.current_gm
        if e.gyro_bias_walk > 0.0:
            self.gyro_bias = self.gyro_bias + e.gyro_bias_walk * math.sqrt(h) * self.streams["bias"].standard_normal(3)
        if e.compass_bias_walk > 0.0:
            self.compass_bias += e.compass_bias_walk * math.sqrt(h) * float(self.streams["bias"].standard_normal())

    # ---------------------------------------------------------------- sensors
    def _due(self, group: str) -> bool:
        period = self.period[group]
        if period <= 0.0:
            return True
        if self.time >= self.next_due[group] - 1e-9:
            self.next_due[group] += period
            return True
        return False

    def _dropped(self, group: str, probability: float) -> bool:
        return probability > 0.0 and self.streams["dropout"].random() < probability

    def _publish(self, initial: bool = False) -> None:
        e = self.effects
        truth = self.state[measurement.MEASURED_INDEX]
        if self.biased:
            truth = truth + np.array([0.0, *self.gyro_bias, 0.0, 0.0, 0.0, self.compass_bias])
        measured = truth + self.noise * self.rng.standard_normal(len(measurement.MEASURED_INDEX))
        for i in MEASURED_ANGLES:
            measured[i] = rigid_body.wrap_angle(float(measured[i]))
        if initial or self.measurement is None:
            self.measurement = measured
        else:
            out = self.measurement.copy()
            for group, index in GROUPS.items():
                if self._due(group) and not self._dropped(group, e.sensor_dropout.get(group, 0.0)):
                    out[list(index)] = measured[list(index)]
                    self.counters[group] += 1
            self.measurement = out
        if e.dvl and not initial and self._due("dvl"):
            self._ping_dvl()

    def _ping_dvl(self) -> None:
        """One DVL ping: bottom lock as a two-state Markov chain, then a valid sample or none."""
        e = self.effects
        lock = self.streams["dvl_lock"]
        if self.dvl_locked and e.dvl_lock_loss_rate > 0.0:
            self.dvl_locked = lock.random() >= 1.0 - math.exp(-e.dvl_lock_loss_rate * e.dvl_period)
        elif not self.dvl_locked:
            self.dvl_locked = lock.random() < 1.0 - math.exp(-e.dvl_period / e.dvl_outage_mean)
        noise = e.dvl_std * self.streams["dvl_noise"].standard_normal(3)   # drawn on every ping
        dropped = self._dropped("dvl", e.sensor_dropout.get("dvl", 0.0))
        self.dvl_valid = self.dvl_locked and not dropped
        if self.dvl_valid:
            self.dvl_velocity = self.state[:3] + noise
        self.counters["dvl"] += 1

    # ------------------------------------------------------------------ truth
    def truth(self) -> dict:
        """The true values of everything an augmented estimator may estimate."""
        nominal = basepath.NOMINAL
        return {
            "state": self.state.copy(),
            "current_ned": self.current.copy(),
            "gyro_bias": self.gyro_bias.copy(),
            "compass_bias": self.compass_bias,
            "log_added_mass_scale": np.log(np.asarray(self.params.added_mass) / np.asarray(nominal.added_mass)),
            "log_drag_scale": np.log(np.asarray(self.params.drag) / np.asarray(nominal.drag)),
            "thrust": np.array(self.thrust, float).copy(),
        }
