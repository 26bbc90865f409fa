"""Per-instant ensemble consistency (orchestration/studies/ensemble_consistency.py) on
synthetic ensembles whose answer is known: chi-square draws of the right dimension sit
in the band about 95 % of the time; too large (over-confident) and too small
(under-confident) ones are flagged on their own side."""
from __future__ import annotations

import numpy as np
import pytest

from subjugator.studies.ensemble_consistency import fused_labels, nees_fractions, nis_fractions, per_set_nis

pytestmark = pytest.mark.unit


def _nees(scale: float, runs: int = 20, steps: int = 3000, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [scale * rng.chisquare(12, steps) for _ in range(runs)]


def test_consistent_ensemble_is_inside_about_95_percent():
    f = nees_fractions(_nees(1.0), 12)
    assert 0.93 <= f.inside <= 0.97 and f.above < 0.05 and f.below < 0.05


def test_over_and_under_confidence_are_flagged_apart():
    over, under = nees_fractions(_nees(1.5), 12), nees_fractions(_nees(0.6), 12)
    assert over.above > 0.9 and over.below == 0.0
    assert under.below > 0.9 and under.above == 0.0


def test_nis_with_varying_dimension_uses_the_band_of_the_sum():
    rng = np.random.default_rng(1)
    dims = [rng.choice([0, 3, 8], 4000) for _ in range(20)]
    nis = [np.array([rng.chisquare(d) if d else 0.0 for d in dim]) for dim in dims]
    f = nis_fractions(nis, dims)
    assert 0.93 <= f.inside <= 0.97


def test_fused_labels_and_per_set_statistics():
    steps = 4001
    k = np.arange(steps)
    counts = {"gyro": k, "tilt": k // 5, "compass": k // 5}     # gyro every step, AHRS every fifth
    dim = np.where(k % 5 == 0, 6, 3)
    dim[0] = 0
    labels = fused_labels(counts, dim)
    assert labels[1] == "gyro" and labels[5] == "gyro+tilt+compass" and labels[0] == ""
    rng = np.random.default_rng(2)
    runs = [{"labels": labels, "nis_dim": dim, "nis": np.array([rng.chisquare(d) if d else 0.0 for d in dim])}
            for _ in range(5)]
    found = per_set_nis(runs)
    assert set(found) == {"gyro", "gyro+tilt+compass"}
    gyro = found["gyro"]
    assert gyro["dimension"] == 3 and gyro["mean_in_band"] and 0.93 < gyro["fraction_in_single_band_95"] < 0.97
    assert gyro["whiteness"]["white"]


def test_a_mislabelled_step_is_left_out():
    counts = {"gyro": np.array([0, 1, 2])}
    assert list(fused_labels(counts, np.array([0, 3, 8]))) == ["", "gyro", "?"]
