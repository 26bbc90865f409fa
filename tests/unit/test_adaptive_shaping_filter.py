"""Preset 0's model of the plants' unmodelled forces: six Gauss-Markov states (a shaping
filter) with their exact discrete transition, and the drag's statistically linearised
gain in the Jacobian (fmus/estimator/adaptive_kalman.py, adaptive_flow_kernel*.py)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from subjugator.fmus.common.measurement import MEASURED_STATES, NOISE_STD
from subjugator.fmus.common.plant_effects import DISTURBANCE_STD, DISTURBANCE_TIME
from subjugator.fmus.common.vehicle import DOF, NOMINAL, mass_matrix_diagonal
from subjugator.fmus.estimator import adaptive_flow_kernel as kernel
from subjugator.fmus.estimator import adaptive_flow_kernel_model as model
from subjugator.fmus.estimator import adaptive_flow_kernel_prediction as prediction
from subjugator.fmus.estimator import adaptive_kalman, adaptive_presets
from subjugator.fmus.estimator.adaptive_kalman import AdaptiveEKF

SIGMA = np.array([NOISE_STD[n] for n in MEASURED_STATES])


def _preset_0() -> AdaptiveEKF:
    return AdaptiveEKF(adaptive_presets.NO_DVL, NOMINAL, SIGMA, 0.01, np.zeros(12), np.full(12, 0.05))


def _dense_expm(a: np.ndarray, h: float) -> np.ndarray:
    """e^{A h} by scaling and squaring of a 30-term Taylor series (reference only)."""
    m = a * h / 2 ** 6
    term, total = np.eye(len(a)), np.eye(len(a))
    for k in range(1, 30):
        term = term @ m / k
        total = total + term
    for _ in range(6):
        total = total @ total
    return total


def test_each_force_is_a_gauss_markov_state_of_the_plants_disturbance() -> None:
    """Prior sigma and driving density 2 sigma^2 / T of a first-order Gauss-Markov process of
    stationary sigma (plant_effects.DISTURBANCE_STD) and time constant T; no white
    acceleration noise on the vehicle states beside them."""
    ekf = _preset_0()
    for d, sigma in zip(DOF, DISTURBANCE_STD):
        i = ekf.index[f"disturbance_{d}"]
        assert ekf.P[i, i] == pytest.approx(sigma ** 2)
        assert ekf.q_diagonal[i] == pytest.approx(2.0 * sigma ** 2 / DISTURBANCE_TIME)
    assert np.all(ekf.q_diagonal[:12] == 0.0)
    assert set(ekf.force_decay) == {0.0, 1.0 / DISTURBANCE_TIME}          # the heave bias, the six forces


def test_a_force_state_accelerates_its_dof_and_decays() -> None:
    ekf = _preset_0()
    x = np.zeros(ekf.n)
    x[ekf.index["disturbance_v"]] = 2.0                   # N
    f = model.derivative(x, np.zeros(6), *ekf.model())
    assert f[1] == pytest.approx(2.0 / mass_matrix_diagonal(NOMINAL)[1])
    assert f[ekf.index["disturbance_v"]] == pytest.approx(-2.0 / DISTURBANCE_TIME)


@pytest.mark.parametrize("h", [0.01, 0.3])
def test_the_transition_and_covariance_flow_with_gauss_markov_states(h: float) -> None:
    """Phi's top rows against a dense e^{A h}: exact to round-off but for the Gauss-Markov
    columns, second order in h there (relative (h / T)^2 / 6 stated); P's flow without Q is
    Phi P Phi' with the augmented block e^{-h / T}."""
    ekf = _preset_0()
    rng = np.random.default_rng(4)
    x = rng.normal(0.0, 0.3, ekf.n)
    x[10] = 0.2
    _, a = kernel.jacobian(x, rng.normal(0.0, 40.0, 6), *ekf.model(), np.zeros(6))
    decay = np.zeros(ekf.n)
    decay[ekf.force_state] = ekf.force_decay
    dense = _dense_expm(a, h)
    top = prediction.transition_top(a, h, decay)
    markov = [ekf.index[f"disturbance_{d}"] for d in DOF]
    others = [j for j in range(ekf.n) if j not in markov]
    np.testing.assert_allclose(top[:, others], dense[:12, others], rtol=1e-12, atol=1e-14)
    bound = (h / DISTURBANCE_TIME) ** 2 / 6 * 1.01 + 1e-12
    assert np.max(np.abs(top[:, markov] - dense[:12, markov])) <= bound * np.max(np.abs(dense[:12, markov]))
    root = rng.normal(size=(ekf.n, ekf.n))
    p = root @ root.T * 1e-3 + np.eye(ekf.n) * 1e-6
    phi = dense.copy()
    phi[:12] = top
    flowed = prediction.covariance_flow(a, p, np.zeros_like(p), h, decay)
    np.testing.assert_allclose(flowed, phi @ p @ phi.T, rtol=1e-11, atol=1e-13 * np.max(np.abs(p)))
    np.testing.assert_allclose(np.diag(phi)[markov], math.exp(-h / DISTURBANCE_TIME), rtol=1e-14)


@pytest.mark.parametrize("mean, variance", [(0.0, 0.0), (0.3, 0.0), (-0.2, 0.0), (0.0, 1e-3), (0.05, 4e-3),
                                            (-0.4, 1e-2)])
def test_the_mean_speed_is_e_abs_v_of_a_gaussian(mean: float, variance: float) -> None:
    if variance == 0.0:
        assert model.mean_speed(mean, variance) == abs(mean)
        return
    sigma = math.sqrt(variance)
    grid = np.linspace(mean - 12 * sigma, mean + 12 * sigma, 200001)
    density = np.exp(-0.5 * (grid - mean) ** 2 / variance) / math.sqrt(2 * math.pi * variance)
    expected = np.trapezoid(np.abs(grid) * density, grid)
    assert model.mean_speed(mean, variance) == pytest.approx(expected, rel=1e-8)


def test_the_drag_gain_at_rest_is_twice_the_mean_speed() -> None:
    """At u = 0 the classical d(|u| u)/du is 0; over a velocity variance s^2 the gain is
    2 s sqrt(2 / pi) (Gelb 1974, sec. 6.2), both rows from the same Jacobian."""
    ekf = _preset_0()
    x = np.zeros(ekf.n)
    variance = np.array([4e-4, 9e-4, 1e-4, 1e-4, 1e-4, 1e-4])
    _, classical = kernel.jacobian(x, np.zeros(6), *ekf.model(), np.zeros(6))
    _, statistical = kernel.jacobian(x, np.zeros(6), *ekf.model(), variance)
    mass = mass_matrix_diagonal(NOMINAL)
    for i in range(6):
        assert classical[i, i] == 0.0
        assert statistical[i, i] == pytest.approx(
            -2.0 * NOMINAL.drag[i] * math.sqrt(variance[i]) * math.sqrt(2.0 / math.pi) / mass[i], rel=1e-12)
