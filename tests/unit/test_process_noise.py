"""The realistic plant's process noise and the estimator's Q derived from it.

The plant's band-limited disturbance (plant_effects.DISTURBANCE_STD, DISTURBANCE_TIME) is
a seeded first-order Gauss-Markov force/moment per DOF, held over each step; every
adaptive-estimator preset's Q is its low-frequency density over the mass squared,
2 sigma^2 T / M^2; and the factor 2 (here and in the thrust-noise term) is checked on
the integral of a simulated Gauss-Markov process.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from subjugator.fmus.common import plant_effects
from subjugator.fmus.common.plant_effects import DISTURBANCE_STD, DISTURBANCE_TIME, PROCESS_NOISE, gauss_markov_step
from subjugator.fmus.common.vehicle import DOF, NOMINAL, mass_matrix_diagonal
from subjugator.fmus.estimator import adaptive_kalman, adaptive_presets
from subjugator.fmus.estimator.adaptive_kalman import AdaptiveEKF
from subjugator.fmus.estimator.adaptive_noise import DISTURBANCE_Q, NOISE_FACTORS
from subjugator.fmus.estimator.adaptive_presets import PRESETS
from subjugator.fmus.estimator.adaptive_noise import TUNED_PRESETS
from subjugator.paths import REPO
from subjugator.fmus.plant.plant_fmu import SubjugatorPlant
from subjugator.engine.inprocess import ModelUnit
from subjugator.systems.definitions import ADAPTIVE, DVL, REALISTIC_SYSTEM

H = 0.01
NO_DRAG = {f"drag_scale_{d}": 1e-12 for d in DOF}


def plant(**parameters) -> SubjugatorPlant:
    unit = ModelUnit("plant", SubjugatorPlant)
    unit.instantiate()
    for name, value in parameters.items():
        unit.set_value(name, value)
    unit.initialize(0.0, None)
    return unit.slave


def disturbances(slave: SubjugatorPlant, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """The disturbance held over each step (N, N.m) and the body velocities after it."""
    held, velocity = [], []
    for k in range(steps):
        held.append(slave.disturbance.copy())
        slave.motor_input.set(np.zeros(6))
        assert slave.do_step(k * H, H)
        velocity.append(slave.state_output.get()[:6])
    return np.array(held), np.array(velocity)


def test_the_realistic_systems_plants_have_the_disturbance() -> None:
    assert PROCESS_NOISE == {**{f"disturbance_std_{d}": s for d, s in zip(DOF, DISTURBANCE_STD)},
                             **{f"disturbance_time_{d}": DISTURBANCE_TIME for d in DOF}}
    for system in (ADAPTIVE, DVL, REALISTIC_SYSTEM):
        parameters = next(p for p in system.parts if p.name == "plant").parameters
        assert {k: parameters[k] for k in PROCESS_NOISE} == PROCESS_NOISE, system.file
        assert not any(parameters.get(f"force_noise_density_{d}", 0.0) for d in DOF), system.file


def test_the_disturbance_is_the_force_applied_over_the_step() -> None:
    """Without drag, Delta nu = tau_d h / M over each step (RK4 is exact for a held force)."""
    slave = plant(**PROCESS_NOISE, **NO_DRAG, seed=4)
    held, velocity = disturbances(slave, 200)
    change = np.diff(np.vstack([np.zeros(6), velocity]), axis=0)
    np.testing.assert_allclose(change * mass_matrix_diagonal(NOMINAL) / H, held, rtol=1e-6, atol=1e-9)


def test_the_disturbance_has_its_sigma_and_time_constant() -> None:
    slave = plant(**PROCESS_NOISE, seed=1)
    held, _ = disturbances(slave, 30_000)                         # 300 s, 200 time constants
    np.testing.assert_allclose(held.std(axis=0), DISTURBANCE_STD, rtol=0.2)
    lag = int(round(DISTURBANCE_TIME / H))
    correlation = [np.corrcoef(held[:-lag, i], held[lag:, i])[0, 1] for i in range(6)]
    np.testing.assert_allclose(correlation, math.exp(-1.0), atol=0.15)


def test_the_disturbance_is_seeded_and_leaves_the_sensor_noise_alone() -> None:
    a, b = plant(**PROCESS_NOISE, seed=3), plant(**PROCESS_NOISE, seed=3)
    assert np.array_equal(disturbances(a, 50)[0], disturbances(b, 50)[0])
    assert not np.array_equal(disturbances(plant(**PROCESS_NOISE, seed=5), 50)[0],
                              disturbances(plant(**PROCESS_NOISE, seed=3), 50)[0])
    quiet, noisy = plant(seed=3), plant(**PROCESS_NOISE, seed=3)
    for slave in (quiet, noisy):
        disturbances(slave, 20)
    error = [s.measurement_output.get()[0] - s.state_output.get()[2] for s in (quiet, noisy)]   # w_meas - w
    assert error[0] == pytest.approx(error[1], abs=1e-15)


def test_every_presets_q_is_its_tuned_factor_of_the_disturbances_density() -> None:
    """Q = factor x 2 sigma^2 T / M^2, the factor the tuning procedure's result.json holds."""
    mass = mass_matrix_diagonal(NOMINAL)
    expected = tuple(2.0 * s ** 2 * DISTURBANCE_TIME / m ** 2 for s, m in zip(DISTURBANCE_STD, mass))
    np.testing.assert_allclose(DISTURBANCE_Q, expected, rtol=1e-15)
    for preset in PRESETS:
        factor, thrust = NOISE_FACTORS[preset.name]
        if preset.disturbance_dofs:       # the disturbance as Gauss-Markov states: variance factor x sigma^2
            assert preset.process_noise == (0.0,) * 6
            np.testing.assert_allclose(np.square(preset.disturbance_std), np.multiply(factor, np.square(DISTURBANCE_STD)),
                                       rtol=1e-15)
        else:
            np.testing.assert_allclose(preset.process_noise, np.multiply(factor, DISTURBANCE_Q), rtol=1e-15)
        assert preset.thrust_uncertainty == pytest.approx(0.2 * thrust if thrust else 0.0)
        if preset.name not in TUNED_PRESETS:
            assert factor == 1.0, preset.name       # the derived Q, untuned (adaptive_noise.py says why)
            continue
        tuned = json.loads((REPO / "results" / "tuning" / f"adaptive_{preset.name}" / "result.json").read_text())
        assert tuned["scenario_set"] == "tuning"
        assert factor == pytest.approx(tuned["best"]["process_noise_scale"], rel=0.05), preset.name
        if "thrust_uncertainty_scale" in tuned["best"]:
            assert thrust == pytest.approx(tuned["best"]["thrust_uncertainty_scale"], rel=0.05), preset.name


def test_a_gauss_markov_integral_grows_at_twice_sigma_squared_t() -> None:
    """Var(int_0^t d) = 2 sigma^2 T (t - T (1 - e^(-t/T))) for a stationary first-order
    Gauss-Markov d: at t >> T, the white density 2 sigma^2 T, not sigma^2 T."""
    rng = np.random.default_rng(11)
    sigma, tc, chains, steps = 1.0, 0.2, 4000, 2000
    d = sigma * rng.standard_normal(chains)
    integral = np.zeros(chains)
    for _ in range(steps):
        integral += d * H
        d = gauss_markov_step(d, sigma, tc, H, rng.standard_normal(chains))
    t = steps * H
    exact = 2 * sigma ** 2 * tc * (t - tc * (1 - math.exp(-t / tc)))
    assert integral.var() == pytest.approx(exact, rel=0.1)
    assert integral.var() > 1.6 * sigma ** 2 * tc * t


def test_the_thrust_noise_term_is_twice_k_f_squared_t_f() -> None:
    """The DVL preset's actuator noise, M^-1 B diag(2 (k f)^2 T_f) B' M^-1 (design choice 3)."""
    config = adaptive_presets.DVL
    ekf = AdaptiveEKF(config, NOMINAL, np.full(8, 0.01), 0.01, np.zeros(12), np.full(12, 0.01))
    forces = np.array([40.0, -20.0, 10.0, 0.0, 30.0, -5.0])
    q = ekf.process_noise(forces)[:6, :6]
    g = ekf.allocation / (ekf.rigid + ekf.added)[:, None]
    density = 2.0 * (config.thrust_uncertainty * forces) ** 2 * config.thrust_error_time
    expected = g @ np.diag(density) @ g.T + np.diag(ekf.q_diagonal[:6])
    np.testing.assert_allclose(q, expected, rtol=1e-12, atol=1e-18)


def test_the_white_force_noise_remains_an_option() -> None:
    assert plant_effects.REALISTIC.get("force_noise_density_u") is None
    slave = plant(force_noise_density_u=0.25, **NO_DRAG)
    _, velocity = disturbances(slave, 2000)
    increments = np.diff(np.concatenate(([0.0], velocity[:, 0])))
    assert increments.std() == pytest.approx(math.sqrt(0.25 * H) / mass_matrix_diagonal(NOMINAL)[0], rel=0.05)


def test_the_fmu_state_restores_the_disturbance_and_the_propeller() -> None:
    slave = plant(**PROCESS_NOISE, thruster_model=1, force_noise_density_v=0.1, seed=6)
    forces = np.random.default_rng(2).normal(0, 30, (120, 6))
    for k in range(60):
        slave.motor_input.set(forces[k])
        slave.do_step(k * H, H)
    saved = json.loads(json.dumps(slave._get_fmu_state()))
    runs = []
    for _ in range(2):
        slave._set_fmu_state(saved)
        for k in range(60, 120):
            slave.motor_input.set(forces[k])
            slave.do_step(k * H, H)
        runs.append((list(slave._real), slave.disturbance.tolist(), list(slave.thruster_state)))
    assert runs[0] == runs[1]


def test_usbl_systems_factor_is_its_tuning_result() -> None:
    """usbl.ssd binds the process-noise factor `make tune-adaptive` chose on its tuning scenario."""
    from subjugator.ssp import read_ssd
    bound = read_ssd(REPO / "systems" / "usbl.ssd").component("estimator").parameters["process_noise_scale"][1]
    tuned = json.loads((REPO / "results" / "tuning" / "adaptive_usbl" / "result.json").read_text())
    assert tuned["scenario_set"] == "tuning" and tuned["scenarios"] == ["usbl_current_0.1_east"]
    assert bound == pytest.approx(tuned["best"]["process_noise_scale"], rel=0.05)
