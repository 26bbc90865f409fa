"""NEES and NIS of a run (orchestration/reports/consistency.py): the chi-square quantiles,
the NEES with the full covariance against e' P^-1 e computed directly, its diagonal
fallback, and the NIS per measurement."""
from __future__ import annotations

import numpy as np
import pytest

from subjugator.fmus.common.vehicle import STATE_NAMES
from subjugator.engine.result import RunResult
from subjugator.reports.consistency import chi2_band, chi2_quantile, consistency_metrics, nees_series


@pytest.mark.parametrize("p, dof, exact, rel", [(0.025, 12, 4.4038, 6e-3), (0.975, 12, 23.3367, 2e-3),
                                                (0.025, 240, 198.98, 5e-4), (0.975, 240, 284.80, 5e-4)])
def test_chi_square_quantiles(p: float, dof: int, exact: float, rel: float) -> None:
    """Against the exact quantiles (incomplete-gamma inversion, as the realism prototype computed them,
    docs/design/realism-prototype.md), within what the module's docstring states."""
    assert chi2_quantile(p, dof) == pytest.approx(exact, rel=rel)


def test_the_band_of_an_average_narrows_with_the_runs() -> None:
    assert chi2_band(12, 20) == pytest.approx((9.9, 14.2), abs=0.06)    # Bar-Shalom et al. 2001, 5.4.2


def _result(with_correlations: bool, rng: np.random.Generator) -> tuple[RunResult, list[np.ndarray]]:
    rows, covariances = 6, []
    columns = ["time"] + [f"plant.{n}" for n in STATE_NAMES] + [f"estimator.{n}" for n in STATE_NAMES] \
        + [f"estimator.P_{n}" for n in STATE_NAMES]
    pairs = [(i, j) for i in range(12) for j in range(i + 1, 12)]
    if with_correlations:
        columns += [f"estimator.rho_{STATE_NAMES[i]}_{STATE_NAMES[j]}" for i, j in pairs]
    columns += ["estimator.nis", "estimator.nis_dim"]
    data = np.zeros((rows, len(columns)))
    for k in range(rows):
        root = rng.normal(size=(12, 12))
        p = root @ root.T / 12 + 0.1 * np.eye(12)
        covariances.append(p)
        sigma = np.sqrt(np.diag(p))
        truth = rng.normal(size=12)
        estimate = truth - rng.multivariate_normal(np.zeros(12), p)
        row = [0.01 * k, *truth, *estimate, *np.diag(p)]
        if with_correlations:
            row += [p[i, j] / (sigma[i] * sigma[j]) for i, j in pairs]
        row += [3.0 * k, 3 if k % 2 else 0]
        data[k] = row
    return RunResult(columns, data, ["plant", "estimator"], 0.0, rows - 1), covariances


def test_nees_uses_the_full_covariance_when_offered() -> None:
    rng = np.random.default_rng(4)
    result, covariances = _result(True, rng)
    nees, full = nees_series(result)
    assert full
    for k, p in enumerate(covariances):
        error = np.array([result.column(f"plant.{n}")[k] - result.column(f"estimator.{n}")[k] for n in STATE_NAMES])
        error[9:] = (error[9:] + np.pi) % (2 * np.pi) - np.pi
        assert nees[k] == pytest.approx(error @ np.linalg.solve(p, error), rel=1e-9)


def test_without_correlations_nees_is_the_diagonal_ones_and_says_so() -> None:
    result, covariances = _result(False, np.random.default_rng(5))
    metrics = consistency_metrics(result)
    assert metrics["nees_covariance"] == "diagonal" and metrics["nees_dim"] == 12
    nees, full = nees_series(result)
    k = 2
    error = np.array([result.column(f"plant.{n}")[k] - result.column(f"estimator.{n}")[k] for n in STATE_NAMES])
    error[9:] = (error[9:] + np.pi) % (2 * np.pi) - np.pi
    assert not full and nees[k] == pytest.approx(np.sum(error ** 2 / np.diag(covariances[k])), rel=1e-9)
    # NIS: sum of NIS over sum of dimensions, over the steps after the initial row
    assert metrics["nis_per_measurement_mean"] == pytest.approx((3 + 9 + 15) / 9)
    assert metrics["nis_updates"] == 3
