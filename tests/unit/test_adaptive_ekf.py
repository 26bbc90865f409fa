"""The adaptive EKF's kernel (fmus/estimator/adaptive_flow_kernel.py and its parts): its analytic
Jacobian against central differences and against the paper's eq 39, its covariance
flow against the paper EKF's exact Lyapunov flow, its Joseph update against the
textbook forms, and its stability with precise sensors."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from subjugator.fmus.common import rigid_body_kernel
from subjugator.fmus.common.measurement import MEASURED_STATES, NOISE_STD
from subjugator.fmus.common.vehicle import NOMINAL, VehicleDynamics
from subjugator.fmus.estimator import adaptive_flow_kernel as kernel
from subjugator.fmus.estimator import adaptive_flow_kernel_model as model
from subjugator.fmus.estimator import adaptive_flow_kernel_prediction as prediction
from subjugator.fmus.estimator import adaptive_kalman, adaptive_presets
from subjugator.fmus.estimator.adaptive_kalman import AdaptiveEKF
from subjugator.fmus.estimator.adaptive_presets import PRESETS
from subjugator.fmus.estimator.kalman_flow_kernel import lyapunov_flow  # the paper EKF's exact flow

SIGMA = np.array([NOISE_STD[n] for n in MEASURED_STATES])
INITIAL_STD = np.array((0.01,) * 6 + (0.1,) * 3 + (0.02,) * 3)


def _filter(config) -> AdaptiveEKF:
    return AdaptiveEKF(config, NOMINAL, SIGMA, 0.01, np.zeros(12), INITIAL_STD)


def _model_arguments(ekf: AdaptiveEKF) -> tuple:
    return ekf.model()


def _jacobian(ekf: AdaptiveEKF, x: np.ndarray, tau: np.ndarray) -> tuple:
    """(f, A) with the classical drag gains (no velocity variance)."""
    return kernel.jacobian(x, tau, *_model_arguments(ekf), np.zeros(6))


def _decay(ekf: AdaptiveEKF) -> np.ndarray:
    decay = np.zeros(ekf.n)
    decay[ekf.force_state] = ekf.force_decay
    return decay


def _random_state(ekf: AdaptiveEKF, rng: np.random.Generator) -> np.ndarray:
    x = rng.normal(0.0, 0.4, ekf.n)
    x[10] = rng.uniform(-1.2, 1.2)
    x[12:] = rng.normal(0.0, 0.3, ekf.n - 12)
    return x


@pytest.mark.parametrize("config", PRESETS, ids=lambda c: c.name)
def test_the_analytic_jacobian_equals_central_differences(config) -> None:
    ekf = _filter(config)
    rng = np.random.default_rng(12)
    arguments = _model_arguments(ekf)
    for _ in range(5):
        x, tau = _random_state(ekf, rng), rng.normal(0.0, 40.0, 6)
        f, a = _jacobian(ekf, x, tau)
        np.testing.assert_allclose(f, model.derivative(x, tau, *arguments), rtol=1e-13, atol=1e-13)
        numeric = np.empty_like(a)
        for j in range(ekf.n):
            step = 1e-6 * max(1.0, abs(x[j]))
            up, down = x.copy(), x.copy()
            up[j] += step
            down[j] -= step
            numeric[:, j] = (model.derivative(up, tau, *arguments)
                             - model.derivative(down, tau, *arguments)) / (2 * step)
        scale = np.maximum(1.0, np.abs(a))
        assert np.max(np.abs(a - numeric) / scale) < 1e-6
        augmented = a[12:].copy()              # the structure covariance_flow relies on: zero rows
        augmented[ekf.force_state - 12, ekf.force_state] += ekf.force_decay   # but -decay on the diagonal
        assert np.all(augmented == 0.0)


def test_without_augmentation_the_model_is_the_papers() -> None:
    """At zero log scale, no current, no force bias, no Coriolis: f and A's 12 x 12 block are eqs 3-11 and 39."""
    ekf = _filter(dataclasses.replace(adaptive_presets.NO_DVL, force_bias_dofs=(), disturbance_dofs=()))
    dynamics = VehicleDynamics(NOMINAL)
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = _random_state(ekf, rng)
        x[12] = 0.0
        tau = rng.normal(0.0, 40.0, 6)
        f, a = _jacobian(ekf, x, tau)
        np.testing.assert_allclose(f[:12], rigid_body_kernel.state_derivative(
            x[:12], tau, dynamics.drag, dynamics.inverse_mass, dynamics.added_mass, np.zeros(3)),
            rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(a[:12, :12], rigid_body_kernel.state_jacobian(
            x[:12], dynamics.drag, dynamics.inverse_mass), rtol=1e-12, atol=1e-14)


def _dense_expm(a: np.ndarray, h: float) -> np.ndarray:
    """e^{A h} by scaling and squaring of a 30-term Taylor series (reference only)."""
    squarings = 6
    m = a * h / 2 ** squarings
    term, total = np.eye(len(a)), np.eye(len(a))
    for k in range(1, 30):
        term = term @ m / k
        total = total + term
    for _ in range(squarings):
        total = total @ total
    return total


@pytest.mark.parametrize("h", [0.01, 0.3])
def test_the_covariance_flow_is_the_exact_flow(h: float) -> None:
    """Without Q, Phi P Phi' equals the paper EKF's exact Lyapunov flow to round-off;
    with Q, Q_d is within its stated second-order error."""
    ekf = _filter(adaptive_presets.REALISTIC)
    rng = np.random.default_rng(5)
    x, tau = _random_state(ekf, rng), rng.normal(0.0, 40.0, 6)
    _, a = _jacobian(ekf, x, tau)
    decay = _decay(ekf)
    np.testing.assert_allclose(prediction.transition_top(a, h, decay), _dense_expm(a, h)[:12], rtol=1e-12,
                               atol=1e-14)
    root = rng.normal(size=(ekf.n, ekf.n))
    p = root @ root.T * 1e-3 + np.eye(ekf.n) * 1e-6
    zero = np.zeros_like(p)
    exact = lyapunov_flow(a, p, zero, h)
    np.testing.assert_allclose(prediction.covariance_flow(a, p, zero, h, decay), exact, rtol=1e-11,
                               atol=1e-13 * np.max(np.abs(p)))
    q = ekf.process_noise(rng.normal(0.0, 50.0, 6))
    assert np.all(np.linalg.eigvalsh(q) >= -1e-18) and np.count_nonzero(q[:6, :6] - np.diag(np.diag(q[:6, :6])))
    with_q = prediction.covariance_flow(a, p, q, h, decay) - exact
    reference = lyapunov_flow(a, p, q, h) - exact          # the exact Q_d
    theta = np.max(np.sum(np.abs(a), axis=0)) * h
    assert np.max(np.abs(with_q - reference)) <= max(theta ** 2, 1e-12) * np.max(np.abs(reference))


def test_the_update_is_the_joseph_form_for_any_gain() -> None:
    ekf = _filter(adaptive_presets.REALISTIC)
    rng = np.random.default_rng(8)
    root = rng.normal(size=(ekf.n, ekf.n))
    p = root @ root.T * 1e-3 + np.eye(ekf.n) * 1e-5
    x = _random_state(ekf, rng)
    rows = np.array([1, 2, 3, 7, 8, 9, 10])
    z = rng.normal(0.0, 0.1, 11)[rows]
    h = np.zeros((len(rows), ekf.n))
    for i, row in enumerate(rows):
        h[i, ekf.row_state[row]] = 1.0
        if ekf.row_bias[row] >= 0:
            h[i, ekf.row_bias[row]] = 1.0
    r = np.diag(ekf.row_variance[rows])
    sensitivity = rng.normal(0.0, 0.1, (ekf.n, 2))
    new_x, new_p, nis, new_sensitivity = kernel.update(x, p, z, ekf.row_state[rows], ekf.row_bias[rows],
                                                       ekf.row_variance[rows], ekf.row_wrap[rows],
                                                       ekf.gain_mask, sensitivity)
    s = h @ p @ h.T + r
    residual = z - h @ x
    residual[3] = (residual[3] + np.pi) % (2 * np.pi) - np.pi
    gain = p @ h.T @ np.linalg.inv(s)
    gain[ekf.gain_mask == 0.0] = 0.0
    joseph = np.eye(ekf.n) - gain @ h
    np.testing.assert_allclose(new_p, joseph @ p @ joseph.T + gain @ r @ gain.T, rtol=1e-9, atol=1e-15)
    expected_x = x + gain @ residual
    expected_x[[9, 11]] = (expected_x[[9, 11]] + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(new_x, expected_x, rtol=1e-10, atol=1e-13)
    assert nis == pytest.approx(residual @ np.linalg.solve(s, residual), rel=1e-10)
    # the consider sensitivity takes the filter's unmasked gain (Bierman): S+ = (I - K H) S
    unmasked = p @ h.T @ np.linalg.inv(s)
    np.testing.assert_allclose(new_sensitivity, sensitivity - unmasked @ h @ sensitivity, rtol=1e-9, atol=1e-14)
    considered = ekf.gain_mask == 0.0
    assert considered.sum() == 5
    np.testing.assert_array_equal(new_x[considered], x[considered])


@pytest.mark.parametrize("config", PRESETS, ids=lambda c: c.name)
def test_the_outputs_are_those_of_the_reported_covariance(config) -> None:
    """The kernel's output vector: x, the variances, the 66 correlations and the augmented
    sigmas of P + S Sigma_c S', computed here from the full matrix."""
    ekf = _filter(config)
    rng = np.random.default_rng(9)
    _fly(ekf, rng.normal(0.0, 40.0, 6), np.ones(11, dtype=bool), 50, rng)
    if ekf.n_consider:
        assert np.abs(ekf.sensitivity).max() > 0.0
    covariance = ekf.reported_covariance()
    sigma = np.sqrt(np.diag(covariance))
    upper_i, upper_j = np.triu_indices(12, 1)
    index = ekf.outputs_index
    expected = np.concatenate((ekf.x[:12], np.diag(covariance)[:12],
                               covariance[upper_i, upper_j] / (sigma[upper_i] * sigma[upper_j]),
                               np.where(index >= 0, ekf.x[index], 0.0), np.where(index >= 0, sigma[index], 0.0),
                               (ekf.nis,)))
    np.testing.assert_allclose(ekf.current_outputs(), expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(ekf.outputs, ekf.current_outputs())


def test_precise_sensors_keep_p_positive_definite() -> None:
    """A sensor 10^4 times more precise than the paper's: the split flow stays stable
    (an explicit Euler step of the Riccati equation diverges there)."""
    ekf = AdaptiveEKF(adaptive_presets.REALISTIC, NOMINAL, SIGMA * 1e-4, 1e-6, np.zeros(12), INITIAL_STD)
    rng = np.random.default_rng(1)
    fuse = np.ones(11, dtype=np.int64)
    for step in range(300):
        ekf.step(rng.normal(0.0, 30.0, 6), rng.normal(0.0, 1e-6, 11), ekf.rows(fuse), 0.01)
    assert ekf.nis_dim == 11
    eigenvalues = np.linalg.eigvalsh(ekf.P)
    assert np.all(np.isfinite(ekf.P)) and eigenvalues.min() > 0.0
    np.testing.assert_array_equal(ekf.P, ekf.P.T)


def test_the_default_config_has_the_paper_ekfs_process_noise() -> None:
    pytest.importorskip("pythonfmu")
    from subjugator.fmus.estimator.ekf_fmu import PROCESS_NOISE
    assert adaptive_presets.PAPER_PROCESS_NOISE == PROCESS_NOISE
    assert adaptive_presets.AdaptiveConfig(name="plain").process_noise == PROCESS_NOISE


def _fly(ekf: AdaptiveEKF, forces: np.ndarray, fuse: np.ndarray, steps: int, rng) -> None:
    for _ in range(steps):
        ekf.step(forces, rng.normal(0.0, 1e-3, 11), ekf.rows(fuse), 0.01)


def test_the_considered_drags_leave_the_estimate_alone() -> None:
    """Preset 0's surge and sway drag only enter the published covariance: x and P are
    those of the same filter without them, to the bit, and P + S Sigma_c S' is larger."""
    plain = _filter(dataclasses.replace(adaptive_presets.NO_DVL, consider_drag=()))
    considered = _filter(adaptive_presets.NO_DVL)
    assert considered.n == plain.n == 20 and considered.n_consider == 2      # 12, log scale, heave force bias, 6 forces
    fuse = np.array([True] * 8 + [False] * 3)
    forces = np.array([60.0, 55.0, 5.0, -5.0, 20.0, 10.0])
    for ekf in (plain, considered):
        _fly(ekf, forces, fuse, 300, np.random.default_rng(4))
    np.testing.assert_array_equal(considered.x, plain.x)
    np.testing.assert_array_equal(considered.P, plain.P)
    extra = considered.reported_covariance() - considered.P
    assert np.all(np.linalg.eigvalsh(extra) > -1e-12) and extra[6, 6] > 0.0 and extra[7, 7] > 0.0


def test_the_drag_sensitivity_is_the_derivative_of_the_error() -> None:
    """S d theta is x_hat (model: nominal drag) minus the estimate of a filter whose model
    has the surge (sway) drag times e^d theta, the same inputs, no measurements (first order)."""
    fuse = np.zeros(11, dtype=bool)
    forces = np.array([60.0, 55.0, 20.0, 10.0, 5.0, -5.0])
    considered = _filter(adaptive_presets.NO_DVL)
    _fly(considered, forces, fuse, 200, np.random.default_rng(5))
    step = 1e-4
    plain = dataclasses.replace(adaptive_presets.NO_DVL, consider_drag=())
    for column, dof in enumerate((0, 1)):
        drag = list(NOMINAL.drag)
        drag[dof] *= np.exp(step)
        other = AdaptiveEKF(plain, dataclasses.replace(NOMINAL, drag=tuple(drag)), SIGMA, 0.01,
                            np.zeros(12), INITIAL_STD)
        _fly(other, forces, fuse, 200, np.random.default_rng(5))
        difference = (considered.x - other.x)[:12] / step
        sensitivity = considered.sensitivity[:12, column]
        assert np.max(np.abs(sensitivity - difference)) < 1e-2 * np.max(np.abs(difference))
        assert np.abs(difference).max() > 1e-3


def test_the_realistic_preset_takes_a_reverse_command_through_the_motor_curve() -> None:
    """A reverse command gives reverse_thrust_ratio of its (saturated) thrust, a forward one
    the command; the other presets take every command at face value."""
    realistic = _filter(adaptive_presets.REALISTIC)
    ratio = adaptive_presets.REVERSE_THRUST_RATIO
    assert 0.7 < ratio < 0.9        # T200: 4.1 of 5.25 kgf
    limit = realistic.thrust_max
    commands = np.array([10.0, -10.0, 0.0, -2.0 * limit, 2.0 * limit, -0.5])
    np.testing.assert_array_equal(realistic.motor_curve(commands),
                                  [10.0, -10.0 * ratio, 0.0, -limit * ratio, 2.0 * limit, -0.5 * ratio])
    for preset in (adaptive_presets.NO_DVL, adaptive_presets.DVL):
        assert _filter(preset).motor_curve(commands) is commands
    # the prediction sees it: a reverse heave push accelerates the vehicle by ratio x as much
    def heave_rate(config, f: float) -> float:
        ekf = _filter(dataclasses.replace(config, thruster_time_constant=0.0))
        ekf.predict(np.array([0.0, 0.0, 0.0, 0.0, f, f]), 0.01)
        return ekf.x[2]
    plain = dataclasses.replace(adaptive_presets.REALISTIC, reverse_thrust_ratio=1.0)
    assert heave_rate(adaptive_presets.REALISTIC, -20.0) == pytest.approx(ratio * heave_rate(plain, -20.0), rel=1e-3)
    assert heave_rate(adaptive_presets.REALISTIC, 20.0) == heave_rate(plain, 20.0)
