"""How the true vehicle may differ from the paper's model: every effect a parameter, all off.

The paper's plant is the estimator's twin (same model, integrator, noise, start, no
disturbance).  This module holds, once, every effect by which the plant FMU
(fmus/plant/plant_fmu.py) can differ from it, with its unit, its default (off:
the paper's plant, bit for bit) and a plausible level with its source
(:data:`REALISTIC`), and the small models that implement them:

* hydrodynamics: per-axis added-mass and drag scales beside ``hydro_scale``;
  Coriolis-centripetal terms C_RB and C_A, restoring forces with W != B and a
  CG-CB offset, linear damping (equations in plant_effects_kernel.py);
* ocean current: the constant NED vector plus a seeded first-order Gauss-Markov
  part on north and east (Fossen 2011 section 8.3);
* thrusters: a jump dead zone, weaker reverse thrust, then a first-order lag or a
  quadratic propeller with motor dynamics (fmus/common/thruster_model.py);
* process noise: band-limited forces and moments (first-order Gauss-Markov, the
  realistic systems' unmodelled forces), and a white force/moment held over each step;
* sensors: gyro and compass biases (turn-on value plus random walk), a period and a
  dropout probability per sensor group, sample counters, and a bottom-lock DVL.

Random streams: the eight sensor noises of eq 35 come from PCG64(seed) as in the
paper's plant, eight draws at every publish whether or not a group samples (so
switching a sensor rate on never changes another draw); each effect has its own
stream PCG64(SeedSequence([seed, k])), k of :data:`STREAMS`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from . import plant_effects_kernel as _plant_effects_kernel_source
from .compiled import compiled_or_source
from .measurement import COUNTER_NAMES, DVL_NAMES, GROUP_NAMES, SENSOR_GROUPS
from .thruster_model import MOTOR_INERTIA, THRUST_COEFFICIENT, TORQUE_COEFFICIENT
from .vehicle import DOF, MOTOR_NAMES

#: The full model's RK4 (plant_effects_kernel.py), compiled where the build could.
plant_effects_kernel = compiled_or_source(_plant_effects_kernel_source)

#: Standard gravity, m/s^2 (W = m g, Fossen 2011 eq 4.1).
GRAVITY = 9.81

CURRENT_TRUTH_NAMES = ("current_true_north", "current_true_east", "current_true_down")
GYRO_BIAS_TRUTH_NAMES = ("gyro_bias_true_p", "gyro_bias_true_q", "gyro_bias_true_r")
THRUST_NAMES = tuple(f"thrust_{m}" for m in MOTOR_NAMES)
#: The plant's outputs beyond the paper's interface (systems/paper.ssd does not declare them).
EFFECT_OUTPUTS = (DVL_NAMES + CURRENT_TRUTH_NAMES + GYRO_BIAS_TRUTH_NAMES + ("compass_bias_true",)
                  + THRUST_NAMES + ("dvl_valid",) + COUNTER_NAMES)

#: Seed offsets k of the effect streams PCG64(SeedSequence([seed, k])).
STREAMS = {"current": 1, "force": 2, "bias": 3, "dropout": 4, "dvl_noise": 5, "dvl_lock": 6,
           "disturbance": 7}


class EffectParameter(NamedTuple):
    """One effect as an FMU parameter: its default is "off"."""

    name: str
    default: float
    unit: str
    meaning: str
    minimum: float | None = 0.0
    exclusive: bool = False
    maximum: float | None = None


def _per_dof(prefix: str, default: float, units: tuple[str, str], meaning: str,
             minimum: float | None = 0.0, exclusive: bool = False) -> list[EffectParameter]:
    return [EffectParameter(f"{prefix}_{d}", default, units[0] if d in "uvw" else units[1],
                            meaning % d, minimum, exclusive) for d in DOF]


#: Every effect parameter, in declaration order.  The sources of the plausible
#: levels are in :data:`REALISTIC`.
EFFECT_PARAMETERS: tuple[EffectParameter, ...] = tuple(
    _per_dof("added_mass_scale", 1.0, ("1", "1"),
             "true added mass in %s over the nominal, on top of hydro_scale", 0.0, True)
    + _per_dof("drag_scale", 1.0, ("1", "1"),
               "true quadratic drag in %s over the nominal, on top of hydro_scale", 0.0, True)
    + _per_dof("linear_damping", 0.0, ("N.s/m", "N.m.s/rad"),
               "linear damping in %s (D_L of Fossen 2011 eq 6.62), on the relative velocity")
    + [EffectParameter("buoyancy_ratio", 1.0, "1",
                       "buoyancy over weight B/W; W - B enters g(eta) (Fossen 2011 eq 4.6)", 0.0, True)]
    + [EffectParameter(f"cg_{a}", 0.0, "m",
                       f"centre of gravity from the centre of buoyancy (the body origin), body {a} "
                       "(M_RB of Fossen 2011 eq 3.44, C_RB, g(eta))", None) for a in "xyz"]
    + [EffectParameter("current_gm_std", 0.0, "m/s",
                       "stationary standard deviation of the first-order Gauss-Markov current on "
                       "north and east each, added to the constant current"),
       EffectParameter("current_gm_time", 100.0, "s",
                       "correlation time of the Gauss-Markov current (c_dot = -c/T + w)", 0.0, True),
       EffectParameter("thruster_time_constant", 0.0, "s",
                       "thruster model 0: first-order lag of each motor's thrust behind its target "
                       "(0: instantaneous)"),
       EffectParameter("thruster_deadband", 0.0, "N",
                       "jump dead zone: a saturated command of magnitude below it gives no thrust, one "
                       "above it its full value"),
       EffectParameter("reverse_thrust_ratio", 1.0, "1",
                       "reverse thrust over forward thrust for the same command magnitude", 0.0, True, 1.0),
       EffectParameter("propeller_thrust_coefficient", THRUST_COEFFICIENT, "N.s2/rad2",
                       "thruster model 1: C_t of the thrust C_t Omega |Omega| (Yoerger et al. 1990)", 0.0, True),
       EffectParameter("propeller_torque_coefficient", TORQUE_COEFFICIENT, "N.m.s2/rad2",
                       "thruster model 1: C_q of the propeller torque C_q Omega |Omega|", 0.0, True),
       EffectParameter("motor_inertia", MOTOR_INERTIA, "kg.m2",
                       "thruster model 1: J of rotor, propeller and entrained water", 0.0, True)]
    + _per_dof("force_noise_density", 0.0, ("N2.s", "N2.m2.s"),
               "two-sided spectral density of the white disturbance force/moment in %s "
               "(per-step sigma sqrt(S/h))")
    + _per_dof("disturbance_std", 0.0, ("N", "N.m"),
               "stationary standard deviation of the band-limited (first-order Gauss-Markov) "
               "disturbance force/moment in %s")
    + _per_dof("disturbance_time", 1.0, ("s", "s"),
               "time constant of the Gauss-Markov disturbance in %s (d_dot = -d/T + w)", 0.0, True)
    + [EffectParameter(f"period_{g}", 0.0, "s",
                       f"sampling period of the {g} sensor (0: a sample at every communication step)")
       for g in SENSOR_GROUPS]
    + [EffectParameter(f"dropout_{g}", 0.0, "1", f"probability that a due {g} sample is lost",
                       0.0, False, 1.0) for g in GROUP_NAMES]
    + [EffectParameter("gyro_bias_std", 0.0, "rad/s", "standard deviation of each gyro axis' turn-on bias"),
       EffectParameter("gyro_bias_walk_density", 0.0, "rad2/s3",
                       "gyro bias random walk: variance growth rate of each axis' bias"),
       EffectParameter("compass_bias_std", 0.0, "rad", "standard deviation of the compass's turn-on bias"),
       EffectParameter("compass_bias_walk_density", 0.0, "rad2/s",
                       "compass bias random walk: variance growth rate of the bias"),
       EffectParameter("dvl_period", 0.2, "s", "DVL ping period", 0.0, True),
       EffectParameter("dvl_std", 0.01, "m/s", "DVL velocity noise, each body axis, per ping"),
       EffectParameter("dvl_lock_loss_rate", 0.0, "1/s", "rate (Poisson) at which the DVL loses bottom lock"),
       EffectParameter("dvl_outage_mean", 2.0, "s", "mean duration of a DVL bottom-lock outage", 0.0, True)])

#: Integer switches (0 off, 1 on): name -> meaning.
EFFECT_SWITCHES = {
    "coriolis": "1: Coriolis-centripetal forces C_RB(nu) nu (Fossen 2011 eq 3.46) and C_A(nu_r) nu_r "
                "(eq 6.43)",
    "dvl": "1: a bottom-lock DVL is fitted (dvl_* outputs, count_dvl)",
    "thruster_model": "0: first-order lag (thruster_time_constant); 1: quadratic propeller with motor "
                      "dynamics, f = C_t Omega |Omega|, J Omega_dot = (C_q/C_t) f_target - C_q Omega |Omega| "
                      "(Yoerger, Cooke and Slotine 1990)",
}

#: The realistic plant's unmodelled forces and moments: a first-order Gauss-Markov
#: disturbance per DOF, N (u v w) and N.m (p q r), and its time constant, s.  The level
#: is that of the unsteady side force of a bluff body shedding vortices: a fluctuating
#: force coefficient of 0.015 on q A = 68 N (the 0.38 m/s circle speed broadside on the
#: 1.36 x 0.70 m side), 1 N, and that force at a 0.2 m arm, 0.2 N.m (Blevins,
#: Flow-Induced Vibration, 2nd ed., 1990, ch. 3, tabulates the fluctuating-lift
#: coefficients of two-dimensional bluff sections; a frame whose shedding is not coherent
#: along it is taken well below them); its
#: band, the shedding frequency f_s = St U / D = 0.2 x 0.38 / 0.70 = 0.11 Hz, T = 1 / (2 pi
#: f_s) = 1.5 s.  Order-of-magnitude levels, not measurements.  Each adaptive-estimator
#: preset's Q derives from them (fmus/estimator/adaptive_presets.py).
DISTURBANCE_STD = (1.0, 1.0, 1.0, 0.2, 0.2, 0.2)
DISTURBANCE_TIME = 1.5
DISTURBANCE_REASON = "unsteady vortex-shedding force of the bluff frame, 1 N (0.2 N.m at 0.2 m)"
DISTURBANCE_TIME_REASON = "1 / (2 pi f_s), f_s = St U / D = 0.11 Hz: the shedding band"

#: Plausible levels for a realistic run, each with its reason or source (the
#: realism prototype's table, docs/design/realism-prototype.md).
REALISTIC: dict[str, tuple[float, str]] = {
    **{f"added_mass_scale_{d}": (s, "the nominal added mass is an equivalent spheroid's; a box frame "
                                    "with thrusters differs by tens of per cent")
       for d, s in zip(DOF, (1.2, 0.8, 1.1, 1.3, 0.9, 1.15))},
    **{f"drag_scale_{d}": (s, "flat-plate drag coefficients of a bluff frame, +-30 %")
       for d, s in zip(DOF, (1.3, 0.75, 1.2, 0.8, 1.25, 0.9))},
    **{f"linear_damping_{d}": (s, "0.1 x the quadratic coefficient: equal to the quadratic drag at "
                                  "0.1 m/s (rad/s); linear damping dominates at low speed (Fossen 2011 "
                                  "section 6.4)")
       for d, s in zip(DOF, (20.6, 47.3, 50.1, 0.63, 3.9, 3.7))},
    "coriolis": (1, "C_RB and C_A exist on any real vehicle"),
    "buoyancy_ratio": (1.005, "AUVs are trimmed slightly positive so that they surface on failure (3.3 N)"),
    "cg_x": (0.005, "a 5 mm forward trim error"),
    "cg_z": (0.02, "CG 2 cm below CB: roll and pitch stability"),
    "current_gm_std": (0.05, "the 0.05 m/s Gauss-Markov current of the realism acceptance runs"),
    "current_gm_time": (100.0, "pool jets and slow water motion vary over a minute or two"),
    "thruster_time_constant": (0.1, "the thruster lag of the realism acceptance runs"),
    "thruster_deadband": (0.5, "ESC dead zone about neutral, 0.5 % of 107 N"),
    "reverse_thrust_ratio": (0.8, "small ROV thrusters give about 0.8 of their forward thrust in reverse "
                                  "(Blue Robotics T200 published curves)"),
    **{f"disturbance_std_{d}": (s, DISTURBANCE_REASON) for d, s in zip(DOF, DISTURBANCE_STD)},
    **{f"disturbance_time_{d}": (DISTURBANCE_TIME, DISTURBANCE_TIME_REASON) for d in DOF},
    "period_heave": (0.1, "the body heave velocity w at 10 Hz, the depth sensor's rate (an idealised "
                          "measurement of w, fmus/common/measurement.py)"),
    "period_gyro": (0.01, "gyro at the step"),
    "period_depth": (0.1, "pressure sensor at 10 Hz"),
    "period_tilt": (0.05, "AHRS at 20 Hz"),
    "period_compass": (0.05, "AHRS at 20 Hz"),
    **{f"dropout_{g}": (0.01, "lost samples (bus errors)") for g in SENSOR_GROUPS},
    "dropout_dvl": (0.02, "lost pings"),
    "gyro_bias_std": (0.002, "turn-on bias 0.1 deg/s of an industrial MEMS gyro"),
    "gyro_bias_walk_density": (1e-10, "rate random walk 1e-5 rad/s/sqrt(s) of an industrial MEMS gyro"),
    "compass_bias_std": (math.radians(0.5), "residual after hard/soft-iron calibration"),
    "compass_bias_walk_density": (4e-8, "drift 2e-4 rad/sqrt(s) with the motor currents"),
    "dvl": (1, "the real vehicle carries a DVL"),
    "dvl_period": (0.2, "5 Hz (Nortek DVL1000: internal trigger 1-8 Hz)"),
    "dvl_std": (0.01, "single-ping precision class of 600 kHz-1 MHz DVLs (Teledyne Pathfinder, "
                      "Nortek DVL1000)"),
    "dvl_lock_loss_rate": (0.01, "lock lost about once in 100 s (the DVL1000 manual lists reverberating "
                                 "enclosures and propeller-wash bubbles: a pool)"),
    "dvl_outage_mean": (2.0, "outages of about 2 s"),
}

#: The process-noise parameter set that every realistic system's plant has (the adaptive,
#: DVL and realistic systems): the Gauss-Markov disturbance at its REALISTIC levels.
PROCESS_NOISE = {name: value for name, (value, _) in REALISTIC.items() if name.startswith("disturbance_")}

#: Parameters that need the full model of plant_effects_kernel.py (the paper's kernel lacks them).
STRUCTURAL = ("coriolis", "buoyancy_ratio", "cg_x", "cg_y", "cg_z", "thruster_time_constant", "thruster_model",
              *(f"linear_damping_{d}" for d in DOF))


@dataclass
class FullModel:
    """The constant arrays of plant_effects_kernel.effects_rk4 for one vehicle."""

    allocation: np.ndarray
    drag: np.ndarray
    linear_damping: np.ndarray
    mass_inverse: np.ndarray
    m_rb: np.ndarray
    added_mass: np.ndarray
    coriolis: int
    restoring: np.ndarray


def skew(a: np.ndarray) -> np.ndarray:
    """S(a), with a x b = S(a) b (Fossen 2011 eq 2.10)."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def full_model(mass: float, inertia, added_mass, drag, allocation: np.ndarray,
               values: dict[str, float]) -> FullModel:
    """The matrices of the full model: M_RB about CO with the CG offset (Fossen 2011 eq 3.44),
    M_A diagonal, W = m g and B = buoyancy_ratio W (eq 4.1), D_L."""
    r_g = np.array([values[f"cg_{a}"] for a in "xyz"])
    m_rb = np.zeros((6, 6))
    m_rb[:3, :3] = mass * np.eye(3)
    m_rb[:3, 3:] = -mass * skew(r_g)
    m_rb[3:, :3] = mass * skew(r_g)
    m_rb[3:, 3:] = np.diag(inertia)
    added = np.asarray(added_mass, dtype=float)
    weight = mass * GRAVITY
    return FullModel(np.ascontiguousarray(allocation, dtype=float), np.asarray(drag, dtype=float),
                     np.array([values[f"linear_damping_{d}"] for d in DOF]),
                     np.linalg.inv(m_rb + np.diag(added)), m_rb, added, int(values["coriolis"]),
                     np.array([weight, values["buoyancy_ratio"] * weight, *r_g]))


def gauss_markov_factors(std: float, time_constant: float, h: float) -> tuple[float, float]:
    """(a, b) of the exact step c+ = a c + b n of c_dot = -c/T + w with stationary sigma
    ``std``: a = exp(-h/T), b = std sqrt(1 - a^2) (the discretisation of a first-order
    Gauss-Markov process; Fossen 2011 section 8.3 models the current this way)."""
    a = math.exp(-h / time_constant)
    return a, std * math.sqrt(1.0 - a * a)


def gauss_markov_step(value: np.ndarray, std: float, time_constant: float, h: float,
                      normal: np.ndarray) -> np.ndarray:
    """One exact step of the Gauss-Markov process (:func:`gauss_markov_factors`)."""
    a, b = gauss_markov_factors(std, time_constant, h)
    return a * value + b * normal


def lock_step(locked: bool, uniform: float, loss_rate: float, outage_mean: float, period: float) -> bool:
    """Bottom lock at the next ping, as a two-state Markov chain: lost with probability
    1 - exp(-rate T), regained with probability 1 - exp(-T / mean outage)."""
    if locked:
        return not (loss_rate > 0.0 and uniform < 1.0 - math.exp(-loss_rate * period))
    return uniform < 1.0 - math.exp(-period / outage_mean)
