"""Filter consistency from a run's signals: NEES against the plant's truth, and NIS.

NEES_k = e_k' P_k^-1 e_k, e = true - estimated vehicle state (the twelve of eq 2,
angle errors wrapped), P_k the estimator's covariance: its variances ``P_<state>``
and, where it offers them, the correlation coefficients ``rho_<a>_<b>``
(SubjugatorAdaptiveEKF); an estimator with variances only (the paper's
SubjugatorEKF) gives the NEES of the diagonal of P, and metrics.json says so.
For a consistent filter NEES_k is chi-square with 12 degrees of freedom (Bar-Shalom,
Li and Kirubarajan, Estimation with Applications to Tracking and Navigation, 2001,
section 5.4.2); NIS_k = r' S^-1 r of the update, chi-square with the number of
fused measurements (``nis_dim``).

Chi-square quantiles by the Wilson-Hilferty approximation (Wilson and Hilferty,
PNAS 17, 1931): within 0.5 % of the exact ones at 12 degrees of freedom (the 2.5 %
quantile 4.38 against 4.40), within 0.05 % at 240 (the band of a 20-run average):
enough for a band, and no scipy.
"""
from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np

from subjugator.fmus.common.vehicle import STATE_NAMES

ANGLES = (9, 10, 11)
#: Vehicle-state dimension of the NEES.
NEES_DIM = len(STATE_NAMES)


def chi2_quantile(p: float, dof: float) -> float:
    """The p-quantile of chi-square with ``dof`` degrees of freedom (Wilson-Hilferty)."""
    z = NormalDist().inv_cdf(p)
    c = 2.0 / (9.0 * dof)
    return dof * max(1.0 - c + z * math.sqrt(c), 0.0) ** 3


def chi2_band(dof: float, runs: int = 1, confidence: float = 0.95) -> tuple[float, float]:
    """Two-sided band of the average of ``runs`` independent chi-square(dof) values:
    chi2(runs dof) / runs at (1 -+ confidence) / 2."""
    tail = 0.5 * (1.0 - confidence)
    return (chi2_quantile(tail, runs * dof) / runs, chi2_quantile(1.0 - tail, runs * dof) / runs)


def covariance_signals(columns: list[str]) -> tuple[list[str], list[tuple[int, int, str]]]:
    """The estimator's variance columns, and its correlation columns present (i, j, name)."""
    variances = [f"estimator.P_{n}" for n in STATE_NAMES]
    pairs = [(i, j, f"estimator.rho_{STATE_NAMES[i]}_{STATE_NAMES[j]}")
             for i in range(NEES_DIM) for j in range(i + 1, NEES_DIM)]
    present = set(columns)
    return variances, [p for p in pairs if p[2] in present]


def nees_series(result) -> tuple[np.ndarray, bool] | None:
    """NEES at every recorded time, and whether the full covariance was used; None
    if the run lacks the truth, the estimate or the variances."""
    variances, pairs = covariance_signals(result.columns)
    needed = ([f"plant.{n}" for n in STATE_NAMES] + [f"estimator.{n}" for n in STATE_NAMES] + variances)
    if any(n not in result.columns for n in needed):
        return None
    error = np.column_stack([result.column(f"plant.{n}") - result.column(f"estimator.{n}")
                             for n in STATE_NAMES])
    for i in ANGLES:
        error[:, i] = (error[:, i] + math.pi) % (2.0 * math.pi) - math.pi
    sigma = np.sqrt(np.column_stack([result.column(v) for v in variances]))
    whitened = error / sigma                      # e' P^-1 e = w' C^-1 w, w = e / sigma
    if not pairs:                                 # C = I: C^-1 w is w (as LAPACK's solve gives it)
        return np.sum(whitened * whitened, axis=1), False
    correlation = np.repeat(np.eye(NEES_DIM)[None], len(error), axis=0)
    for i, j, name in pairs:
        correlation[:, i, j] = correlation[:, j, i] = result.column(name)
    solved = np.linalg.solve(correlation, whitened[:, :, None])[:, :, 0]
    return np.sum(whitened * solved, axis=1), len(pairs) == NEES_DIM * (NEES_DIM - 1) // 2


def consistency_metrics(result, after: float = 0.0) -> dict[str, object]:
    """metrics.json's NEES and NIS figures (empty if the run lacks their signals)."""
    metrics: dict[str, object] = {}
    time = result.column("time")
    series = nees_series(result) if len(time) >= 2 else None
    if series is not None:
        nees, full = series
        keep = time[1:] >= after                  # the initial row is the prior, not an estimate
        values = nees[1:][keep]
        low, high = chi2_band(NEES_DIM)
        metrics["nees_mean"] = float(np.mean(values))
        metrics["nees_max"] = float(np.max(values))
        metrics["nees_dim"] = NEES_DIM
        metrics["nees_fraction_in_95_band"] = float(np.mean((values >= low) & (values <= high)))
        metrics["nees_covariance"] = "full" if full else "diagonal"
    if "estimator.nis" in result.columns and "estimator.nis_dim" in result.columns and len(time) >= 2:
        nis, dim = result.column("estimator.nis")[1:], result.column("estimator.nis_dim")[1:]
        if np.sum(dim) > 0:
            fused = dim > 0
            metrics["nis_per_measurement_mean"] = float(np.sum(nis[fused]) / np.sum(dim[fused]))
            metrics["nis_updates"] = int(np.count_nonzero(dim))
    return metrics
