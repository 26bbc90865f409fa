"""The statistics behind the evaluation's claims, with no dependency beyond numpy and
the standard library: so that a number in a report comes with how sure it is.

* the percentile bootstrap confidence interval of a mean (Efron and Tibshirani, An
  Introduction to the Bootstrap, 1993, section 13.3), resampled with a fixed seed so a
  report is reproducible;
* paired comparisons of two candidates on the same scenarios and seeds: the paired
  t test (Student's t on the differences) and the Wilcoxon signed-rank test with the
  normal approximation, tie and zero corrections (Hollander, Wolfe and Chicken,
  Nonparametric Statistical Methods, 3rd ed. 2014, section 3.1), and Holm's step-down
  adjustment for several comparisons (Holm, Scand. J. Statistics 6, 1979);
* the two-sided chi-square band of an average of N chi-square values (Bar-Shalom, Li
  and Kirubarajan, Estimation with Applications to Tracking and Navigation, 2001,
  section 5.4.2), quantiles by Wilson-Hilferty (PNAS 17, 1931);
* the normalised autocorrelation whiteness test (Bar-Shalom et al. 2001, section
  5.4.2, eq 5.4.2-9): rho(j) = sum_k x_k' x_k+j / sqrt(sum x_k' x_k sum x_k+j' x_k+j),
  approximately normal with variance 1 / (K m) for a white m-dimensional sequence of
  K samples (1 / (N K m) for the mean over N independent runs).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

from subjugator.reports.consistency import chi2_band, chi2_quantile

from .stats import t_cdf

__all__ = ["bootstrap_ci", "paired_t", "wilcoxon_signed_rank", "paired_test", "holm", "chi2_band",
           "chi2_quantile", "normalised_autocorrelation", "whiteness", "Whiteness", "PairedTest"]

#: Resamples of a bootstrap interval: the interval's ends move by < 1 % of its width.
BOOTSTRAP_RESAMPLES = 4000
#: The p-value below which a comparison is called significant.
ALPHA = 0.05


def bootstrap_ci(values, confidence: float = 0.95, resamples: int = BOOTSTRAP_RESAMPLES,
                 seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of ``values`` (one value: that value twice)."""
    data = np.asarray(values, dtype=float)
    if data.size == 0:
        raise ValueError("bootstrap_ci: no values")
    if data.size == 1:
        return float(data[0]), float(data[0])
    draws = np.random.default_rng(seed).integers(0, data.size, size=(resamples, data.size))
    means = data[draws].mean(axis=1)
    tail = 0.5 * (1.0 - confidence)
    return float(np.quantile(means, tail)), float(np.quantile(means, 1.0 - tail))


@dataclass(frozen=True)
class PairedTest:
    """A paired comparison of a and b on the same cases: the mean of a - b, and the tests."""

    count: int
    mean_difference: float
    t_statistic: float
    t_p_value: float
    wilcoxon_statistic: float      # W+, the sum of the ranks of the positive differences
    wilcoxon_p_value: float
    nonzero: int = 0               # pairs with a - b != 0 (W+ ranges over 0..nonzero (nonzero + 1) / 2)

    @property
    def a_larger(self) -> bool:
        """Whether a tends to exceed b in Wilcoxon's sense: W+ above its mean under no difference."""
        return self.wilcoxon_statistic > self.nonzero * (self.nonzero + 1) / 4.0


def paired_t(a, b) -> tuple[float, float]:
    """Student's t of the paired differences a - b and its two-sided p-value."""
    d = np.asarray(a, float) - np.asarray(b, float)
    n = d.size
    if n < 2:
        raise ValueError("paired_t: needs at least two pairs")
    sd = float(np.std(d, ddof=1))
    if sd == 0.0:
        return (0.0, 1.0) if float(np.mean(d)) == 0.0 else (math.copysign(math.inf, float(np.mean(d))), 0.0)
    t = float(np.mean(d)) / (sd / math.sqrt(n))
    return t, 2.0 * t_cdf(-abs(t), n - 1)            # the lower tail: no cancellation for tiny p


def _ranks(values: np.ndarray) -> np.ndarray:
    """Ranks 1..n, ties given their mean rank."""
    order = np.argsort(values, kind="mergesort")
    ranks = np.empty(values.size)
    sorted_values = values[order]
    start = 0
    while start < values.size:
        end = start
        while end + 1 < values.size and sorted_values[end + 1] == sorted_values[start]:
            end += 1
        ranks[order[start:end + 1]] = 0.5 * (start + end) + 1.0
        start = end + 1
    return ranks


def wilcoxon_signed_rank(a, b) -> tuple[float, float]:
    """W+ of the paired differences a - b (zeros dropped) and its two-sided p-value by the
    normal approximation with continuity and tie corrections."""
    d = np.asarray(a, float) - np.asarray(b, float)
    d = d[d != 0.0]
    n = d.size
    if n == 0:
        return 0.0, 1.0
    ranks = _ranks(np.abs(d))
    w_plus = float(np.sum(ranks[d > 0]))
    mean = n * (n + 1) / 4.0
    _, counts = np.unique(np.abs(d), return_counts=True)
    variance = n * (n + 1) * (2 * n + 1) / 24.0 - float(np.sum(counts ** 3 - counts)) / 48.0
    if variance <= 0.0:
        return w_plus, 1.0
    z = (abs(w_plus - mean) - 0.5) / math.sqrt(variance)
    return w_plus, min(1.0, math.erfc(max(z, 0.0) / math.sqrt(2.0)))     # 2 (1 - Phi(z)), no cancellation


def paired_test(a, b) -> PairedTest:
    """Both paired tests of a against b."""
    t, tp = paired_t(a, b)
    w, wp = wilcoxon_signed_rank(a, b)
    d = np.asarray(a, float) - np.asarray(b, float)
    return PairedTest(len(a), float(np.mean(d)), t, tp, w, wp, int(np.count_nonzero(d)))


def holm(p_values: list[float]) -> list[float]:
    """Holm's step-down adjusted p-values, in the order given."""
    m = len(p_values)
    order = sorted(range(m), key=lambda i: p_values[i])
    adjusted, running = [0.0] * m, 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p_values[i]))
        adjusted[i] = running
    return adjusted


def normalised_autocorrelation(sequence, lags: int) -> np.ndarray:
    """rho(1..lags) of a K x m (or K) sequence, eq 5.4.2-9 of Bar-Shalom et al. 2001."""
    x = np.asarray(sequence, dtype=float)
    x = x[:, None] if x.ndim == 1 else x
    rho = np.empty(lags)
    for j in range(1, lags + 1):
        head, tail = x[:-j], x[j:]
        rho[j - 1] = np.sum(head * tail) / math.sqrt(np.sum(head * head) * np.sum(tail * tail))
    return rho


@dataclass(frozen=True)
class Whiteness:
    """The whiteness test's outcome: rho at each lag, the band every lag must stay in
    (Bonferroni over the lags, so the whole test has the stated size), and the verdict."""

    rho: tuple[float, ...]
    band: float
    white: bool


def whiteness(sequences: list, lags: int = 10, confidence: float = 0.95) -> Whiteness:
    """The test on the mean over runs of each run's rho(1..lags); ``sequences``: one K_i x m
    (or K_i) array per run, each zero-mean under the hypothesis."""
    rhos = [normalised_autocorrelation(s, lags) for s in sequences]
    samples = sum(np.asarray(s).size for s in sequences)
    mean = np.mean(rhos, axis=0)
    z = NormalDist().inv_cdf(1.0 - 0.5 * (1.0 - confidence) / lags)
    band = z / math.sqrt(samples)
    return Whiteness(tuple(float(r) for r in mean), float(band), bool(np.all(np.abs(mean) <= band)))
