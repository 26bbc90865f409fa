"""The evaluation's statistics (orchestration/studies/inference.py) against values
computed independently (scipy 1.17.1's chi2.ppf, ttest_rel and wilcoxon with
method="approx", correction=True, printed once and written here) and against
their definitions on data whose answer is known."""
from __future__ import annotations

import numpy as np
import pytest

from subjugator.studies.inference import (bootstrap_ci, chi2_band, holm, normalised_autocorrelation,
                                             paired_t, paired_test, whiteness, wilcoxon_signed_rank)

pytestmark = pytest.mark.unit

A = [1.2, 3.4, 2.2, 5.1, 0.3, 2.8, 4.4, 1.9]
B = [1.0, 2.9, 2.5, 4.0, 0.1, 2.0, 4.6, 1.1]


def test_chi2_band_matches_the_exact_quantiles():
    low, high = chi2_band(12)
    assert low == pytest.approx(4.40378851, rel=5e-3) and high == pytest.approx(23.33666416, rel=5e-3)
    low, high = chi2_band(12, runs=20)                     # the band of a 20-run average
    assert low == pytest.approx(9.94919256, rel=5e-4) and high == pytest.approx(14.24012419, rel=5e-4)


def test_paired_t_matches_scipy():
    t, p = paired_t(A, B)
    assert t == pytest.approx(2.192814309543812, rel=1e-9)
    assert p == pytest.approx(0.06441061938717527, rel=1e-6)


def test_wilcoxon_matches_scipy_normal_approximation():
    w_plus, p = wilcoxon_signed_rank(A, B)
    assert w_plus == 31.0                                   # scipy's min(W+, W-) = 5 of 36
    assert p == pytest.approx(0.07968802567429142, rel=1e-6)


def test_a_clear_shift_is_significant_and_no_shift_is_not():
    rng = np.random.default_rng(1)
    base = rng.normal(10.0, 3.0, 20)
    shifted = paired_test(base + 1.0 + rng.normal(0.0, 0.3, 20), base)
    assert shifted.t_p_value < 1e-6 and shifted.wilcoxon_p_value < 1e-3 and shifted.mean_difference > 0.8
    same = paired_test(base + rng.normal(0.0, 0.3, 20), base)
    assert same.wilcoxon_p_value > 0.05


def test_holm_adjusts_step_down():
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])


def test_bootstrap_interval_covers_the_mean_at_about_its_level():
    rng = np.random.default_rng(2)
    covered = 0
    for trial in range(200):
        sample = rng.exponential(1.0, 20)                   # skewed, true mean 1
        low, high = bootstrap_ci(sample, seed=trial)
        assert low <= np.mean(sample) <= high
        covered += low <= 1.0 <= high
    assert 0.85 <= covered / 200 <= 0.99                    # percentile bootstrap, n = 20: a little under 95 %


def test_bootstrap_is_reproducible_and_narrows_with_more_data():
    rng = np.random.default_rng(3)
    small, large = rng.normal(0, 1, 10), rng.normal(0, 1, 1000)
    assert bootstrap_ci(small) == bootstrap_ci(small)
    width = lambda v: np.subtract(*bootstrap_ci(v)[::-1])  # noqa: E731
    assert width(large) < 0.25 * width(small)


def test_whiteness_passes_white_noise_and_fails_a_correlated_sequence():
    rng = np.random.default_rng(4)
    white = [rng.normal(size=(2000, 3)) for _ in range(5)]
    assert whiteness(white).white
    coloured = []
    for _ in range(5):
        e = rng.normal(size=2000)
        x = np.empty(2000)
        x[0] = e[0]
        for k in range(1, 2000):
            x[k] = 0.3 * x[k - 1] + e[k]                    # AR(1): rho(1) = 0.3
        coloured.append(x)
    test = whiteness(coloured)
    assert not test.white and test.rho[0] == pytest.approx(0.3, abs=0.03)


def test_normalised_autocorrelation_of_a_constant_sign_pattern():
    x = np.array([1.0, -1.0] * 50)                          # rho(1) = -1, rho(2) = +1
    rho = normalised_autocorrelation(x, 2)
    assert rho == pytest.approx([-1.0, 1.0])


def test_tiny_p_values_are_not_rounded_to_zero_and_the_direction_is_wilcoxons():
    rng = np.random.default_rng(5)
    base = rng.normal(0.0, 1.0, 200)
    test = paired_test(base + 2.0 + rng.normal(0.0, 0.5, 200), base)
    assert 0.0 < test.wilcoxon_p_value < 1e-20 and 0.0 < test.t_p_value < 1e-20
    assert test.a_larger and not paired_test(base, base + 2.0 + rng.normal(0.0, 0.5, 200)).a_larger
