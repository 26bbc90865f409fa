"""The continuous EKF of eqs 34-39 and its split integration.

* convergence on a vehicle at rest from a wrong initial estimate;
* the measurement flow is solved exactly: Joseph form = information form,
  and = a fine numerical integration of eqs 36-37's measurement terms;
* stability at large steps (the docstring's stiffness argument), against an
  explicit Euler step of the full Riccati equation 37, which fails;
* the Jacobian A of eq 39 against finite differences of the model.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from subjugator.fmus.common.measurement import MEASURED_INDEX, MEASURED_STATES, NOISE_STD, selection_matrix
from subjugator.fmus.common.vehicle import NOMINAL, VehicleDynamics
from helpers import rk4_step
from subjugator.fmus.estimator.kalman import ContinuousEKF

SENSOR_STD = np.array([NOISE_STD[n] for n in MEASURED_STATES])
#: Spectral densities of the acceleration noise (m^2/s^3, rad^2/s^3); the
#: estimator FMU's defaults, restated so that this file tests the filter alone.
PROCESS = np.array([1e-4, 1e-4, 1e-2, 1e-2, 1e-2, 1e-2])
DEPTH, YAW = 8, 11


def is_spd(p: np.ndarray) -> bool:
    """Finite, symmetric and positive definite (Cholesky succeeds)."""
    if not np.all(np.isfinite(p)) or not np.allclose(p, p.T, rtol=0, atol=1e-12 * np.abs(p).max()):
        return False
    try:
        np.linalg.cholesky(p)
    except np.linalg.LinAlgError:
        return False
    return True


def at_rest_truth() -> np.ndarray:
    """True state: at rest, level, heading north, 2 m deep."""
    x = np.zeros(12)
    x[DEPTH] = 2.0
    return x


def run_at_rest(ekf: ContinuousEKF, sensor_std: np.ndarray, h: float, steps: int,
                seed: int = 3, check_every_step: bool = True) -> np.ndarray:
    """Feed noisy measurements of the resting vehicle with zero thrust; every step
    P must stay symmetric positive definite and the estimate finite."""
    rng = np.random.default_rng(seed)
    truth = at_rest_truth()
    for k in range(steps):
        z = truth[MEASURED_INDEX] + sensor_std * rng.standard_normal(len(sensor_std))
        ekf.step(np.zeros(6), z, h)
        if check_every_step or k == steps - 1:
            assert np.all(np.isfinite(ekf.state)), f"NaN/inf estimate at step {k}"
            assert is_spd(ekf.covariance), f"P not SPD at step {k}"
    return truth


# ------------------------------------------------------------------------ convergence
def test_converges_for_a_vehicle_at_rest() -> None:
    """Depth 1 m off and yaw 0.3 rad off, P0 large: after 20 s at 100 Hz the
    measured states are within 3 sensor sigmas of the truth (in fact the filter
    averages, so well within), with P SPD and finite at every step."""
    initial = at_rest_truth()
    initial[DEPTH] += 1.0
    initial[YAW] += 0.3
    p0 = np.diag([1.0] * 6 + [4.0] * 3 + [0.5] * 3)
    ekf = ContinuousEKF(NOMINAL, PROCESS, SENSOR_STD ** 2, initial, p0)
    truth = run_at_rest(ekf, SENSOR_STD, h=0.01, steps=2000)
    error = ekf.state[MEASURED_INDEX] - truth[MEASURED_INDEX]
    assert np.all(np.abs(error) < 3.0 * SENSOR_STD), dict(zip(MEASURED_STATES, error))
    # The filter is confident about what it measures: variance below the sensor's.
    measured_variance = np.diag(ekf.covariance)[MEASURED_INDEX]
    assert np.all(measured_variance < SENSOR_STD ** 2)
    # Unmeasured states (u v x y) are only weakly observable; their error must
    # nevertheless be consistent with the filter's own variance.
    unmeasured = np.array([0, 1, 6, 7])
    sigma = np.sqrt(np.diag(ekf.covariance)[unmeasured])
    assert np.all(np.abs(ekf.state[unmeasured] - truth[unmeasured]) < 3.0 * sigma)


# ------------------------------------------------------------ the measurement flow
def random_spd(rng: np.random.Generator, n: int, low: float, high: float) -> np.ndarray:
    """An SPD matrix with eigenvalues in [low, high] and random eigenvectors."""
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return (q * rng.uniform(low, high, n)) @ q.T


def test_joseph_update_equals_information_form() -> None:
    """correct() must realise P+^-1 = P^-1 + H' R^-1 H and P+^-1 x+ = P^-1 x + H' R^-1 z,
    R the sensor variance (R/h of the continuous model), to 1e-9."""
    rng = np.random.default_rng(5)
    h_mat = selection_matrix()
    r = np.diag(SENSOR_STD ** 2)
    for _ in range(20):
        p = random_spd(rng, 12, 1e-2, 1.0)
        x = rng.normal(scale=0.05, size=12)              # small angles: no wrapping
        z = h_mat @ x + rng.normal(scale=0.05, size=8)
        ekf = ContinuousEKF(NOMINAL, PROCESS, SENSOR_STD ** 2, x, p)
        ekf.correct(z)
        info_expected = np.linalg.inv(p) + h_mat.T @ np.linalg.inv(r) @ h_mat
        info_actual = np.linalg.inv(ekf.covariance)
        assert np.linalg.norm(info_actual - info_expected) <= 1e-9 * np.linalg.norm(info_expected)
        vec_expected = np.linalg.solve(p, x) + h_mat.T @ np.linalg.solve(r, z)
        np.testing.assert_allclose(info_actual @ ekf.state, vec_expected,
                                   rtol=0, atol=1e-9 * np.abs(vec_expected).max())


def test_measurement_flow_matches_fine_integration() -> None:
    """Over a step h with z held, the measurement terms of eqs 36-37,
        x_dot = P H' R^-1 (z - H x),  P_dot = -P H' R^-1 H P,  R = sigma^2 h,
    integrated here with 2000 RK4 substeps, must give what correct() gives."""
    rng = np.random.default_rng(9)
    h_mat = selection_matrix()
    h = 0.05
    r_inv = np.diag(1.0 / (SENSOR_STD ** 2 * h))
    p = random_spd(rng, 12, 1e-5, 1e-3)
    x = rng.normal(scale=0.02, size=12)
    z = h_mat @ x + SENSOR_STD * rng.standard_normal(8)
    ekf = ContinuousEKF(NOMINAL, PROCESS, SENSOR_STD ** 2, x, p)
    ekf.correct(z)

    def flow(y: np.ndarray) -> np.ndarray:
        xs, ps = y[:12], y[12:].reshape(12, 12)
        gain = ps @ h_mat.T @ r_inv
        return np.concatenate((gain @ (z - h_mat @ xs), (-gain @ h_mat @ ps).ravel()))

    y = np.concatenate((x, p.ravel()))
    n = 2000
    for _ in range(n):
        y = rk4_step(flow, y, h / n)
    np.testing.assert_allclose(ekf.state, y[:12], rtol=0, atol=1e-9)
    np.testing.assert_allclose(ekf.covariance, y[12:].reshape(12, 12), rtol=0,
                               atol=1e-8 * np.abs(p).max())


# ---------------------------------------------------------------------- stiffness
@pytest.mark.parametrize("h, steps", [(0.1, 200), (1.0, 60)])
def test_split_integration_is_stable_at_large_steps(h: float, steps: int) -> None:
    """With very precise sensors (sigma = 1e-4) R^-1 is huge and eq 37 is stiff;
    the split scheme must still keep P SPD and finite at h = 0.1 s and 1 s,
    and the measured states must still be tracked."""
    sensor = np.full(8, 1e-4)
    initial = at_rest_truth()
    initial[DEPTH] += 0.5
    ekf = ContinuousEKF(NOMINAL, PROCESS, sensor ** 2, initial, np.eye(12))
    truth = run_at_rest(ekf, sensor, h=h, steps=steps)
    error = ekf.state[MEASURED_INDEX] - truth[MEASURED_INDEX]
    assert np.all(np.abs(error) < 3.0 * sensor)


def test_split_integration_is_stable_at_large_steps_while_moving() -> None:
    """The docstring and the estimator FMU promise stability "at any step".  The
    prediction half is explicit RK4 on P_dot = A P + P A' + Q; with the vehicle
    cruising at its terminal surge speed under 2 x 50 N, the drag Jacobian is
    A_uu = -2 d_u |u| / M_u ~ -3.4 /s, and u is not measured, so the measurement
    flow cannot rescue P_uu.  Here h = 1 s: P must still stay SPD and finite."""
    dyn = VehicleDynamics(NOMINAL)
    tau = dyn.thrust_to_tau(np.array([50.0, 50.0, 0, 0, 0, 0]))
    truth = at_rest_truth()
    truth[0] = math.sqrt(100.0 / NOMINAL.drag[0])          # steady state: stays there
    np.testing.assert_allclose(dyn.derivative(truth, tau)[:6], 0.0, atol=1e-12)
    sensor = np.full(8, 1e-4)
    ekf = ContinuousEKF(NOMINAL, PROCESS, sensor ** 2, truth, np.diag([1e-4] * 6 + [1e-2] * 6))
    rng = np.random.default_rng(4)
    for k in range(30):
        truth[6] += truth[0] * 1.0        # exact: steady cruise north, nothing measured changes
        z = truth[MEASURED_INDEX] + sensor * rng.standard_normal(8)
        ekf.step(tau, z, 1.0)
        assert is_spd(ekf.covariance), (
            f"P not SPD at step {k}: P_uu = {ekf.covariance[0, 0]:.3g}, "
            f"min eig = {np.linalg.eigvalsh(ekf.covariance).min():.3g}")


def euler_riccati_step(ekf: ContinuousEKF, p: np.ndarray, r_spectral: np.ndarray,
                       h: float) -> np.ndarray:
    """One explicit Euler step of the full eq 37, P + h (A P + P A' + G Q G' - P H' R^-1 H P)."""
    a = ekf.jacobian(ekf.state)
    h_mat = selection_matrix()
    p_dot = a @ p + p @ a.T + ekf.process - p @ h_mat.T @ np.linalg.inv(r_spectral) @ h_mat @ p
    return p + h * p_dot


def test_explicit_euler_riccati_fails_where_split_succeeds() -> None:
    """The reason for the split: at h = 0.01 with the default sensors, R = sigma^2 h
    makes -P H' R^-1 H P a decay rate of order P / sigma^2 per step, far beyond
    Euler's stability limit, so the explicit step overshoots P below zero (or
    blows up) within a few steps, while the split filter from the same P0 stays SPD."""
    h = 0.01
    p0 = np.diag([0.01 ** 2] * 6 + [0.1 ** 2] * 3 + [0.02 ** 2] * 3)   # the FMU's default P0
    initial = at_rest_truth()
    r_spectral = np.diag(SENSOR_STD ** 2 * h)

    reference = ContinuousEKF(NOMINAL, PROCESS, SENSOR_STD ** 2, initial, p0)
    p = p0.copy()
    broke_at = None
    for k in range(50):
        p = euler_riccati_step(reference, p, r_spectral, h)
        p = 0.5 * (p + p.T)
        if not is_spd(p):
            broke_at = k
            break
    assert broke_at is not None and broke_at < 10, "explicit Euler of eq 37 stayed SPD"

    split = ContinuousEKF(NOMINAL, PROCESS, SENSOR_STD ** 2, initial, p0)
    run_at_rest(split, SENSOR_STD, h=h, steps=50)


def test_explicit_euler_riccati_diverges_even_from_steady_state() -> None:
    """Not only a bad start: linearised about its own steady state p* = sigma sqrt(Q h)
    the scalar rate equation p_dot = Q - p^2 / (sigma^2 h) has the rate
    -2 sqrt(Q / h) / sigma = -400 /s for a gyro (Q = 1e-2, sigma = 5e-3), so
    h |lambda| = 4 > 2: an Euler perturbation grows by |1 - 4| = 3 per step."""
    sigma, q, h = NOISE_STD["p"], 1e-2, 0.01
    p_star = sigma * math.sqrt(q * h)
    p = p_star * 1.001
    for _ in range(20):
        p = p + h * (q - p * p / (sigma ** 2 * h))
        if not (p > 0.0 and math.isfinite(p)):
            break
    assert not (p > 0.0 and math.isfinite(p)), "Euler stayed positive from 0.1 % off p*"
    # The split filter's measured-rate variance settles instead: run it and compare
    # with the same scalar problem (predict p += Q h, update with variance sigma^2)
    # iterated by hand; the weak coupling to roll through T changes it by << 0.1 %.
    ekf = ContinuousEKF(NOMINAL, PROCESS, SENSOR_STD ** 2, at_rest_truth(), np.eye(12) * 1e-4)
    run_at_rest(ekf, SENSOR_STD, h=h, steps=300, check_every_step=False)
    scalar = 1e-4
    for _ in range(300):
        scalar = scalar + q * h                              # prediction (A_pp = 0 at rest)
        scalar = scalar - scalar ** 2 / (scalar + sigma ** 2)  # measurement update
    assert ekf.covariance[3, 3] == pytest.approx(scalar, rel=1e-3)


# ------------------------------------------------------------------------- eq 39: A
def test_jacobian_matches_finite_differences() -> None:
    """A = d a / d x (eq 39) must equal central differences of the nominal model."""
    rng = np.random.default_rng(2)
    ekf = ContinuousEKF(NOMINAL, PROCESS, SENSOR_STD ** 2, np.zeros(12), np.eye(12))
    model = VehicleDynamics(NOMINAL)
    eps = 1e-6
    for _ in range(30):
        x = np.concatenate((rng.uniform(-1, 1, 6), rng.uniform(-5, 5, 3),
                            [rng.uniform(-3, 3), rng.uniform(-1.2, 1.2), rng.uniform(-3, 3)]))
        tau = rng.normal(scale=30.0, size=6)
        numeric = np.empty((12, 12))
        for j in range(12):
            d = np.zeros(12)
            d[j] = eps
            numeric[:, j] = (model.derivative(x + d, tau) - model.derivative(x - d, tau)) / (2 * eps)
        analytic = ekf.jacobian(x)
        np.testing.assert_allclose(analytic, numeric, rtol=0,
                                   atol=1e-6 * max(1.0, np.abs(numeric).max()))
