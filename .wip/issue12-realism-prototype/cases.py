"""The acceptance cases: plant effects, estimator configuration and initial offset, chosen once.

Each factory returns a :class:`closed_loop.Case`; ``closed_loop.py NAME`` runs one, and
``evaluate.py`` runs them all (with their seeds) and writes results/.
"""
from __future__ import annotations

import math
from dataclasses import replace


import basepath
from adaptive_ekf import GLOBAL_SCALE, SPLIT_SCALES, AdaptiveEKFConfig
from closed_loop import Case
from plant_effects import PlantEffects

NOMINAL = basepath.NOMINAL
DEG = math.pi / 180.0

#: Initial estimate minus truth (12 states) for every acceptance run: velocities 5 mm/s,
#: rates 2 mrad/s, north/east 3 cm (the vehicle starts at a surveyed mark in the pool),
#: depth 5 cm, roll/pitch 0.6 deg, heading 1.1 deg; each inside the filter's 1-sigma P0.
#: The augmented states start at their prior means (scale 1, no current, no bias), which
#: is the offset from their truth.
INITIAL_OFFSET = (0.005, -0.005, 0.005, 0.002, -0.002, 0.002, 0.03, -0.03, 0.05, 0.01, -0.01, 0.02)

#: Without a DVL: one global log scale (observable from the heave and yaw dynamics), the
#: paper's Q and sensors.
NO_DVL = AdaptiveEKFConfig(scales=GLOBAL_SCALE)

#: With a DVL, for the paper-physics plant: separate log scales of drag (estimated) and of
#: added mass (consider states: only the first seconds excite them, and an EKF updating them
#: from noise-driven steady motion drifts) on u v w r; the NED current; acceleration noise
#: 1e-4 on every axis and a 20 % thrust uncertainty, which cover the learning transient.
DVL = AdaptiveEKFConfig(
    scales=SPLIT_SCALES, scale_std=(0.5,) * 4 + (0.2,) * 4,    # drag: a factor 1.65, added mass: 20 % (1 sigma)
    consider_states=tuple(s[0] for s in SPLIT_SCALES if s[1] == "added"),
    estimate_current=True, thrust_uncertainty=0.2, thrust_error_time=0.2,
    process_noise=(1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4))

#: The realistic filter: the DVL filter plus what a real vehicle has: gyro biases
#: (estimated), the compass bias (a consider state: not observable without position fixes,
#: carried in P), force biases in heave, roll and pitch (W - B, CG offset), Fossen's Coriolis
#: terms of the nominal masses, the thrusters' nominal (datasheet) lag, and 1e-3 acceleration
#: noise in roll and pitch, whose unmodelled CG coupling is the largest for their inertia.
REALISTIC_FILTER = AdaptiveEKFConfig(
    scales=SPLIT_SCALES, scale_std=(0.5,) * 4 + (0.2,) * 4,    # drag: a factor 1.65, added mass: 20 % (1 sigma)
    consider_states=("compass_bias",) + tuple(s[0] for s in SPLIT_SCALES if s[1] == "added"),
    estimate_current=True, estimate_gyro_bias=True,
    estimate_compass_bias=True, force_bias_dofs=("w", "p", "q"), coriolis=True,
    thruster_time_constant=0.08,                            # nominal (datasheet) lag; the plant's is 0.1 s
    thrust_uncertainty=0.2, thrust_error_time=0.2,          # dead zone, reverse asymmetry, lag error
    process_noise=(1e-4, 1e-4, 1e-4, 1e-3, 1e-3, 1e-4),
    gyro_bias_std=0.005, gyro_bias_walk=2e-5, compass_bias_std=1.0 * DEG, compass_bias_walk=4e-4)

#: Current of the DVL cases: 0.1 m/s setting 30 deg east of north, plus Gauss-Markov.
CURRENT = (0.1 * math.cos(30 * DEG), 0.1 * math.sin(30 * DEG), 0.0)

#: The realistic plant: every effect on, at plausible levels (the reason for each value is
#: in README.md, "Realistic case").
REALISTIC_PLANT = PlantEffects(
    added_mass_scale=(1.2, 0.8, 1.1, 1.3, 0.9, 1.15),       # +-30 %: strip theory vs a box frame
    drag_scale=(1.3, 0.75, 1.2, 0.8, 1.25, 0.9),
    linear_damping=tuple(0.1 * d for d in NOMINAL.drag),    # equal to the quadratic drag at 0.1 m/s (rad/s)
    coriolis=True,
    buoyancy_ratio=1.005,                                   # 0.5 % positively buoyant (surfaces on failure)
    cg_offset=(0.005, 0.0, 0.02),                           # CG 2 cm below CB, 5 mm forward
    current_ned=CURRENT, current_gm_std=0.05, current_gm_time=100.0,
    thruster_time_constant=0.1, thruster_deadband=0.5, reverse_thrust_ratio=0.8,
    force_noise_density=(0.25, 0.25, 0.25, 0.01, 0.01, 0.01),
    sensor_period={"depth": 0.1, "heave": 0.1, "tilt": 0.05, "compass": 0.05, "gyro": 0.0},
    sensor_dropout={"depth": 0.01, "heave": 0.01, "tilt": 0.01, "compass": 0.01, "gyro": 0.01, "dvl": 0.02},
    gyro_bias_std=0.002, gyro_bias_walk=1e-5,
    compass_bias_std=0.5 * DEG, compass_bias_walk=2e-4,
    dvl=True, dvl_period=0.2, dvl_std=0.01, dvl_lock_loss_rate=0.01, dvl_outage_mean=2.0)


def paper() -> Case:
    """Today's paper run: scale 1, no effect, the paper's EKF, seed 0."""
    return Case(name="paper")


def paper_scaled(scale: float) -> Case:
    return Case(name=f"paper_ekf_scale_{scale:g}", effects=PlantEffects(hydro_scale=scale),
                initial_offset=INITIAL_OFFSET)


def no_dvl(scale: float, seed: int = 0) -> Case:
    return Case(name=f"adaptive_no_dvl_scale_{scale:g}", effects=PlantEffects(hydro_scale=scale, seed=seed),
                estimator="adaptive", ekf=NO_DVL, initial_offset=INITIAL_OFFSET)


def dvl_current(seed: int = 0) -> Case:
    return Case(name="adaptive_dvl_current",
                effects=PlantEffects(current_ned=CURRENT, current_gm_std=0.05, current_gm_time=100.0,
                                     dvl=True, seed=seed),
                estimator="adaptive", ekf=DVL, initial_offset=INITIAL_OFFSET)


def paper_current(seed: int = 0) -> Case:
    return replace(dvl_current(seed), name="paper_ekf_current", estimator="paper")


def dvl_axes(seed: int = 0) -> Case:
    return Case(name="adaptive_dvl_surge_drag_x2_sway_x0.5",
                effects=PlantEffects(drag_scale=(2.0, 0.5, 1.0, 1.0, 1.0, 1.0), dvl=True, seed=seed),
                estimator="adaptive", ekf=DVL, initial_offset=INITIAL_OFFSET)


def realistic(seed: int = 0) -> Case:
    return Case(name="adaptive_realistic", effects=replace(REALISTIC_PLANT, seed=seed),
                estimator="adaptive", ekf=REALISTIC_FILTER, initial_offset=INITIAL_OFFSET)


def realistic_no_dvl(seed: int = 0) -> Case:
    """The realistic plant with the DVL removed (not an acceptance case: shows why it is needed)."""
    return replace(realistic(seed), name="adaptive_realistic_without_dvl",
                   effects=replace(REALISTIC_PLANT, seed=seed, dvl=False))


# --- consistency (NEES) runs: the filter's model is the plant's, initial error drawn from P0
MATCHED_Q = (1e-6, 1e-6, 1e-4, 1e-4, 1e-4, 1e-4)   # the paper's Q (m^2/s^3, rad^2/s^3)


def _matched_force_density(q=MATCHED_Q) -> tuple:
    """Plant white force density S_i = Q_i M_i^2 (N^2 s): the acceleration noise the filter assumes."""
    mass = basepath.vehicle.mass_matrix_diagonal(NOMINAL)
    return tuple(float(qi * mi ** 2) for qi, mi in zip(q, mass))


def matched_no_dvl(seed: int = 0) -> Case:
    """Matched twin for NEES: plant = filter model (scale 1 unknown to the filter), plant
    process noise = the filter's Q, initial error drawn from P0; today's sensors, no DVL."""
    return Case(name="matched_no_dvl",
                effects=PlantEffects(force_noise_density=_matched_force_density(), seed=seed),
                estimator="adaptive", ekf=NO_DVL, initial_offset="draw")


MATCHED_DVL_FILTER = replace(DVL, process_noise=MATCHED_Q, thrust_uncertainty=0.0,
                             estimate_gyro_bias=True, estimate_compass_bias=True,
                             consider_states=DVL.consider_states + ("compass_bias",),
                             current_time=100.0, current_walk=2 * 0.05 ** 2 / 100.0, current_std=0.05,
                             gyro_bias_std=0.002, gyro_bias_walk=1e-5,
                             compass_bias_std=0.5 * DEG, compass_bias_walk=2e-4)


def matched_dvl(seed: int = 0) -> Case:
    """Matched twin with the DVL: zero-mean Gauss-Markov current, gyro and compass biases,
    all with the filter's statistics, DVL at 5 Hz, the other sensors at every step."""
    return Case(name="matched_dvl",
                effects=PlantEffects(force_noise_density=_matched_force_density(), seed=seed,
                                     current_gm_std=0.05, current_gm_time=100.0,
                                     gyro_bias_std=0.002, gyro_bias_walk=1e-5,
                                     compass_bias_std=0.5 * DEG, compass_bias_walk=2e-4, dvl=True),
                estimator="adaptive", ekf=MATCHED_DVL_FILTER, initial_offset="draw")


# --- ablations and cross-checks (seed 0 each): what each design choice buys
def ablation_no_lag_model(seed: int = 0) -> Case:
    """Realistic plant, the realistic filter without its nominal thruster lag."""
    return replace(realistic(seed), name="ablation_realistic_filter_without_lag_model",
                   ekf=replace(REALISTIC_FILTER, thruster_time_constant=0.0))


def ablation_compass_estimated(seed: int = 0) -> Case:
    """Realistic plant, the compass bias updated like any state instead of a consider state."""
    return replace(realistic(seed), name="ablation_compass_bias_estimated",
                   ekf=replace(REALISTIC_FILTER, consider_states=tuple(
                       n for n in REALISTIC_FILTER.consider_states if n != "compass_bias")))


def ablation_added_mass_estimated(seed: int = 0) -> Case:
    """Realistic plant, the added-mass scales estimated instead of considered."""
    return replace(realistic(seed), name="ablation_added_mass_estimated",
                   ekf=replace(REALISTIC_FILTER, consider_states=("compass_bias",)))


def ablation_no_thrust_uncertainty(seed: int = 0) -> Case:
    """Realistic plant, the realistic filter without the thrust-proportional process noise."""
    return replace(realistic(seed), name="ablation_realistic_filter_without_thrust_uncertainty",
                   ekf=replace(REALISTIC_FILTER, thrust_uncertainty=0.0))


def no_dvl_perfect_start(scale: float, seed: int = 0) -> Case:
    """The no-DVL case started from the true state (no initial offset): the estimator's own floor."""
    return replace(no_dvl(scale, seed), name=f"adaptive_no_dvl_scale_{scale:g}_no_initial_offset",
                   initial_offset=(0.0,) * 12)


def cross_realistic_filter_on_current(seed: int = 0) -> Case:
    """The realistic filter (lag 0.08 s, Coriolis) on the paper-physics plant with a current."""
    return replace(dvl_current(seed), name="cross_realistic_filter_on_paper_plant_current",
                   ekf=REALISTIC_FILTER)


CASES = {
    "paper": paper,
    "no_dvl_0.5": lambda: no_dvl(0.5), "no_dvl_0.6": lambda: no_dvl(0.6), "no_dvl_1": lambda: no_dvl(1.0),
    "no_dvl_2": lambda: no_dvl(2.0), "no_dvl_4": lambda: no_dvl(4.0),
    "paper_4": lambda: paper_scaled(4.0), "paper_0.5": lambda: paper_scaled(0.5),
    "dvl_current": dvl_current, "paper_current": paper_current, "dvl_axes": dvl_axes,
    "realistic": realistic, "realistic_no_dvl": realistic_no_dvl,
    "matched_no_dvl": matched_no_dvl, "matched_dvl": matched_dvl,
    "ablation_no_lag_model": lambda: ablation_no_lag_model(),
    "ablation_compass_estimated": lambda: ablation_compass_estimated(),
    "ablation_added_mass_estimated": lambda: ablation_added_mass_estimated(),
    "cross_realistic_filter_on_current": lambda: cross_realistic_filter_on_current(),
    "ablation_no_thrust_uncertainty": lambda: ablation_no_thrust_uncertainty(),
}
