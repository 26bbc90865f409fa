"""The evaluation's tables from synthetic runs (orchestration/studies/evaluation.py): the
worst case names its scenario, a failed run is counted and left out, a clear difference
is called for the better candidate, and none is called where there is none."""
from __future__ import annotations

import numpy as np
import pytest

from subjugator.studies.evaluation import comparisons, metric_rows

pytestmark = pytest.mark.unit


def _runs(offset: float, rng, failed=()):
    runs = {}
    for scenario in ("a", "b"):
        for seed in range(20):
            itae = 100.0 + (50.0 if scenario == "b" else 0.0) + rng.normal(0, 5) + offset
            runs[(scenario, seed)] = None if (scenario, seed) in failed else {
                "itae_m_s2": itae, "settling_time_s": 5.0, "settled": True, "rms_error_m": 0.1,
                "heading_rms_deg": 1.0, "thrust_tv_N_per_s": 20.0 + rng.normal(0, 1), "nees_in_band": 0.9}
    return runs


def test_rows_and_verdicts():
    rng = np.random.default_rng(0)
    observed = {"smc+ekf": _runs(0.0, rng), "pd+ekf": _runs(20.0, rng, failed={("a", 3)}),
                "flpd+ekf": _runs(0.0, rng)}
    rows = {(r["metric"], r["candidate"]): r for r in metric_rows(observed)}
    pd = rows[("itae_m_s2", "pd+ekf")]
    assert pd["runs"] == 39 and pd["failed"] == 1 and pd["worst_scenario"] == "b"
    assert pd["ci_low"] < pd["mean"] < pd["ci_high"]
    tests = {(r["metric"], r["a"], r["b"]): r for r in comparisons(observed)}
    assert tests[("itae_m_s2", "smc+ekf", "pd+ekf")]["verdict"] == "smc+ekf better"
    assert tests[("itae_m_s2", "smc+ekf", "pd+ekf")]["pairs"] == 39
    assert tests[("itae_m_s2", "pd+ekf", "flpd+ekf")]["verdict"] == "flpd+ekf better"
    assert tests[("thrust_tv_N_per_s", "smc+ekf", "flpd+ekf")]["verdict"] == "not significant"
    assert tests[("settling_time_s", "smc+ekf", "flpd+ekf")]["verdict"] == "not significant"   # all equal
