"""The evaluation's measurements and statistics: candidates (controller x estimator) over
scenarios x seeds, paired (every candidate runs every scenario with the same seeds).

Per run (:func:`analyse`, in the run's process), from every step, on the plant's truth:

* ``itae_m_s2``: ITAE of the 3-D true position error, integral of t |p - p_d| dt;
* ``settling_time_s``: the project's position settling (orchestration/reports/metrics.py:
  within 0.5 m to the end of the first 100 s); a run that never settles counts as its
  duration, and the report says how many did not;
* ``rms_error_m``: RMS of the true position error over the second half of the run;
* ``heading_rms_deg``: RMS of the wrapped heading error over the second half, deg;
* ``thrust_tv_N_per_s``: the thrust's total variation after settling, mean over motors;
* ``nees_in_band``: the share of instants the run's NEES (12 vehicle states) is inside
  the single-run 95 % band of chi2(12) (0.95 for a consistent filter; the paper's EKF
  publishes its variances only, so its NEES is that of the diagonal of P).

Over runs (:func:`metric_rows`): mean, 95 % percentile-bootstrap interval, worst case
and its scenario and seed.  Paired comparisons (:func:`comparisons`): the Wilcoxon
signed-rank test on the per-(scenario, seed) differences decides, Holm-adjusted over
the comparisons of one metric, and its direction is Wilcoxon's (W+ against its mean;
the paired t and the mean difference are given beside it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from subjugator.engine.result import RunResult
from subjugator.reports.consistency import NEES_DIM, nees_series
from subjugator.reports.metrics import compute_metrics, heading_error, position_error

from .ensemble_consistency import consistency_arrays, nees_run_fractions
from .inference import ALPHA, bootstrap_ci, holm, paired_test
from .runner import RunReport, RunTask, failed

CONTROLLERS = ("smc", "pd", "flpd")
ESTIMATORS = ("ekf", "adaptive")
#: Every candidate, in the report's order: each controller with the paper EKF, then the adaptive EKF.
CANDIDATES = tuple(f"{c}+{e}" for e in ESTIMATORS for c in CONTROLLERS)
#: Rows kept of a run's series for the figures (every tenth: 0.1 s).
SERIES_EVERY = 10


@dataclass(frozen=True)
class Metric:
    key: str
    label: str
    unit: str
    lower_is_better: bool = True


METRICS = (Metric("itae_m_s2", "ITAE", "m s^2"), Metric("settling_time_s", "settling time", "s"),
           Metric("rms_error_m", "true error RMS, 2nd half", "m"),
           Metric("heading_rms_deg", "heading error RMS, 2nd half", "deg"),
           Metric("thrust_tv_N_per_s", "thrust TV after settling", "N/s"),
           Metric("nees_in_band", "NEES share in 95 % band", "1", lower_is_better=False))


def measure(result: RunResult) -> tuple[dict, dict]:
    """A complete run's metrics and the arrays the report needs."""
    t = result.column("time")
    error = position_error(result)
    heading = heading_error(result)
    second = t >= 0.5 * t[-1]
    base = compute_metrics(result, tracking_bound=math.inf)
    settle = base.get("settling_time_s")
    metrics = {"itae_m_s2": base["itae_m_s2"],
               "settling_time_s": float(t[-1]) if settle is None else settle,
               "settled": settle is not None,
               "rms_error_m": float(np.sqrt(np.mean(error[second] ** 2))),
               "heading_rms_deg": float(np.degrees(np.sqrt(np.mean(heading[second] ** 2)))),
               "thrust_tv_N_per_s": base.get("thrust_total_variation_N_per_s")}
    arrays: dict[str, np.ndarray] = {"time": t[::SERIES_EVERY], "error": error[::SERIES_EVERY]}
    series = nees_series(result)
    if series is not None:
        nees, full = series
        metrics["nees_in_band"] = nees_run_fractions(nees, NEES_DIM).inside
        metrics["nees_covariance"] = "full" if full else "diagonal"
        arrays["nees"] = nees
    arrays.update(consistency_arrays(result))
    return metrics, arrays


def analyse(task: RunTask, result: RunResult, wall: float, cpu: float) -> RunReport:
    """The evaluation's analysis of one run, in the run's process."""
    spec = task.spec
    if not result.ok:
        return failed(spec, f"{task.experiment.system}: {result.error}", wall=wall)
    metrics, arrays = measure(result)
    metrics["wall_time_s"] = wall
    metrics["cpu_time_s"] = cpu
    return RunReport(spec.index, spec.run_id, "ok", metrics=metrics, arrays=arrays, wall_time_s=wall)


def _value(metrics: dict | None, key: str) -> float:
    value = None if metrics is None else metrics.get(key)
    return float("nan") if value is None else float(value)


def metric_rows(observed: dict[str, dict[tuple[str, int], dict | None]]) -> list[dict]:
    """Per metric and candidate: mean, 95 % bootstrap CI, worst case with its scenario and
    seed, runs counted.  ``observed``: candidate -> (scenario, seed) -> metrics (None: failed)."""
    rows = []
    for metric in METRICS:
        for candidate, runs in observed.items():
            keys = list(runs)
            values = np.array([_value(runs[k], metric.key) for k in keys])
            ok = ~np.isnan(values)
            row = {"metric": metric.key, "candidate": candidate, "runs": int(ok.sum()),
                   "failed": int(sum(runs[k] is None for k in keys))}
            if metric.key == "settling_time_s":
                row["not_settled"] = int(sum(1 for k in keys if runs[k] is not None and not runs[k].get("settled")))
            if ok.any():
                worst = int(np.nanargmax(values) if metric.lower_is_better else np.nanargmin(values))
                low, high = bootstrap_ci(values[ok])
                row.update(mean=float(np.mean(values[ok])), ci_low=low, ci_high=high,
                           worst=float(values[worst]), worst_scenario=keys[worst][0], worst_seed=keys[worst][1])
            rows.append(row)
    return rows


#: The paired comparisons: each controller pair with one estimator, each estimator pair with one controller.
def comparison_pairs() -> list[tuple[str, str]]:
    pairs = []
    for e in ESTIMATORS:
        pairs += [(f"{a}+{e}", f"{b}+{e}") for i, a in enumerate(CONTROLLERS) for b in CONTROLLERS[i + 1:]]
    pairs += [(f"{c}+adaptive", f"{c}+ekf") for c in CONTROLLERS]
    return pairs


def comparisons(observed: dict[str, dict[tuple[str, int], dict | None]]) -> list[dict]:
    """Paired tests of a against b on the (scenario, seed) both completed, per metric."""
    rows = []
    for metric in METRICS:
        found = []
        for a, b in comparison_pairs():
            if a not in observed or b not in observed:
                continue
            keys = [k for k in observed[a] if k in observed[b]]
            x = np.array([_value(observed[a][k], metric.key) for k in keys])
            y = np.array([_value(observed[b][k], metric.key) for k in keys])
            ok = ~np.isnan(x) & ~np.isnan(y)
            if ok.sum() < 2:
                continue
            test = paired_test(x[ok], y[ok])
            low, high = bootstrap_ci(x[ok] - y[ok])
            found.append({"metric": metric.key, "a": a, "b": b, "pairs": int(ok.sum()),
                          "mean_difference": test.mean_difference, "ci_low": low, "ci_high": high,
                          "wilcoxon_p": test.wilcoxon_p_value, "t": test.t_statistic, "t_p": test.t_p_value,
                          "a_larger": test.a_larger})
        for row, adjusted in zip(found, holm([r["wilcoxon_p"] for r in found])):
            row["holm_p"] = adjusted
            a_larger = row.pop("a_larger")
            if adjusted >= ALPHA:
                row["verdict"] = "not significant"
            else:
                a_better = (not a_larger) == _lower(metric.key)
                row["verdict"] = f"{row['a'] if a_better else row['b']} better"
        rows += found
    return rows


def _lower(key: str) -> bool:
    return next(m.lower_is_better for m in METRICS if m.key == key)
