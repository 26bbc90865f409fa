"""kalman.lyapunov_flow: the exact flow of P_dot = A P + P A' + Q with A, Q constant,
which replaced RK4 in the EKF's prediction (eq 37 without its measurement term)."""
from __future__ import annotations

import numpy as np
import pytest

from helpers import rk4_step
from subjugator.fmus.estimator.kalman import lyapunov_flow


def random_problem(seed: int, scale: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    a = scale * rng.normal(size=(12, 12))
    m = rng.normal(size=(12, 12))
    q = np.diag(rng.uniform(0.1, 1.0, size=12))
    return a, m @ m.T + np.eye(12), q


def fine_rk4(a: np.ndarray, p: np.ndarray, q: np.ndarray, h: float, n: int) -> np.ndarray:
    for _ in range(n):
        p = rk4_step(lambda x: a @ x + x @ a.T + q, p, h / n)
    return p


@pytest.mark.parametrize("seed, scale, h", [(1, 0.3, 0.01), (2, 0.5, 0.3), (3, 1.0, 1.0)])
def test_matches_a_converged_fine_integration(seed: int, scale: float, h: float) -> None:
    """RK4 with 4000 sub-steps is converged to ~1e-15 relative; the flow must agree to 1e-12."""
    a, p, q = random_problem(seed, scale)
    reference = fine_rk4(a, p, q, h, 4000)
    assert np.abs(lyapunov_flow(a, p, q, h) - reference).max() <= 1e-12 * np.abs(reference).max()


def long_double_series(a: np.ndarray, p: np.ndarray, q: np.ndarray, h: float) -> np.ndarray:
    """The flow's Taylor series to 60 terms in long double (x87: a 64-bit mantissa), on
    sub-steps of ||A||_inf tau <= 1/4: converged far below double round-off."""
    a, p, q = (np.asarray(x, np.longdouble) for x in (a, p, q))
    substeps = max(1, int(np.ceil(4.0 * float(np.abs(a).sum(axis=1).max()) * h)))
    tau = np.longdouble(h) / substeps
    for _ in range(substeps):
        term = tau * (a @ p + p @ a.T + q)
        total = p + term
        for k in range(2, 60):
            term = tau / k * (a @ term + term @ a.T)
            total = total + term
        p = total
    return p


def test_every_entry_is_exact_to_round_off_of_its_own_scale() -> None:
    """Variances that span six decades (as the EKF's position and rate variances do) each
    come out within a few eps of their own scale sqrt(P_ii P_jj), not only of the largest
    entry (measured worst of these 100 problems: 10.5 eps).  A series cut where the terms
    fall below round-off of the largest entry left the small entries of the paper's P
    5,400 eps off."""
    assert np.finfo(np.longdouble).eps < 1e-18, (
        "the reference needs an extended-precision long double (x87, as on linux x86_64, "
        "the platform the kernels are built for)")
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(100):
        scale, h = rng.choice([0.1, 0.5, 2.0]), float(rng.choice([0.01, 0.1]))
        a = scale * rng.normal(size=(12, 12)) * (rng.random((12, 12)) < 0.3)      # sparse, as eq 39's A
        m = rng.normal(size=(12, 12)) * 10.0 ** rng.uniform(-3.0, 0.0, 12)       # rows over 3 decades
        p, q = m @ m.T, np.diag(rng.uniform(0.0, 1e-3, 12))
        p = 0.5 * (p + p.T)
        reference = long_double_series(a, p, q, h)
        entry_scale = np.sqrt(np.outer(np.diag(reference), np.diag(reference))).astype(float)
        error = np.abs(lyapunov_flow(a, p, q, h) - reference) / entry_scale
        worst = max(worst, float(error.max()) / np.finfo(float).eps)
    assert worst <= 16.0, f"{worst:.1f} eps"


def test_closed_form_of_a_scalar_decay() -> None:
    """A = -a I, Q = q I: P(h) = e^{-2 a h} P + q (1 - e^{-2 a h}) / (2 a) I, exactly."""
    decay, noise, h = 3.4, 0.7, 2.0
    p0 = np.diag(np.linspace(0.5, 5.0, 12))
    expected = np.exp(-2 * decay * h) * p0 + noise * (1 - np.exp(-2 * decay * h)) / (2 * decay) * np.eye(12)
    result = lyapunov_flow(-decay * np.eye(12), p0, noise * np.eye(12), h)
    np.testing.assert_allclose(result, expected, rtol=1e-13, atol=1e-15)


def test_one_long_step_equals_many_short_ones_and_stays_positive_definite() -> None:
    """A flow composes: one step of h equals ten of h/10; at ||A|| h ~ 50 RK4 would explode."""
    a, p, q = random_problem(4, 2.0)
    a -= 8.0 * np.eye(12)                               # stable, fast
    long = lyapunov_flow(a, p, q, 2.0)
    short = p
    for _ in range(10):
        short = lyapunov_flow(a, short, q, 0.2)
    np.testing.assert_allclose(long, short, rtol=1e-10, atol=1e-12 * np.abs(long).max())
    assert np.linalg.eigvalsh(0.5 * (long + long.T)).min() > 0.0
    assert np.abs(fine_rk4(a, p, q, 2.0, 1)).max() > 1e6 * np.abs(long).max()   # one RK4 step blows up


def test_zero_step_is_the_identity_and_a_non_finite_jacobian_is_refused() -> None:
    a, p, q = random_problem(5, 0.3)
    np.testing.assert_array_equal(lyapunov_flow(a, p, q, 0.0), p)
    a[3, 4] = np.nan
    with pytest.raises(FloatingPointError, match="not finite"):
        lyapunov_flow(a, p, q, 0.01)
