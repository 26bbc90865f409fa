"""Mean, spread and the Student-t confidence interval of a metric over the seeds of
one grid point, with no dependency beyond the standard library (scipy is not
one of the project's)."""
from __future__ import annotations

import math
import statistics
from dataclasses import dataclass

#: The confidence level of the intervals in summary.csv.
CONFIDENCE = 0.95


def _incomplete_beta_fraction(a: float, b: float, x: float) -> float:
    """The continued fraction of the regularised incomplete beta (Lentz's method)."""
    tiny, qab, qap, qam = 1e-300, a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 300):
        for numerator in (m * (b - m) * x / ((qam + 2 * m) * (a + 2 * m)),
                          -(a + m) * (qab + m) * x / ((a + 2 * m) * (qap + 2 * m))):
            d = 1.0 + numerator * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + numerator / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < 1e-15:
            break
    return h


def regularized_beta(a: float, b: float, x: float) -> float:
    """I_x(a, b), the regularised incomplete beta function."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    log_front = (math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b)
                 + a * math.log(x) + b * math.log1p(-x))
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(log_front) * _incomplete_beta_fraction(a, b, x) / a
    return 1.0 - math.exp(log_front) * _incomplete_beta_fraction(b, a, 1.0 - x) / b


def t_cdf(t: float, dof: float) -> float:
    """P(T <= t) for Student's t with ``dof`` degrees of freedom."""
    tail = 0.5 * regularized_beta(dof / 2.0, 0.5, dof / (dof + t * t))
    return 1.0 - tail if t >= 0 else tail


def t_quantile(p: float, dof: float) -> float:
    """The t with P(T <= t) = p (bisection on t_cdf: monotone, 1e-12 in t)."""
    if not 0.0 < p < 1.0 or dof <= 0:
        raise ValueError(f"t_quantile({p}, {dof}): needs 0 < p < 1 and dof > 0")
    if p < 0.5:
        return -t_quantile(1.0 - p, dof)
    low, high = 0.0, 1.0
    while t_cdf(high, dof) < p:
        high *= 2.0
    for _ in range(200):
        middle = 0.5 * (low + high)
        if t_cdf(middle, dof) < p:
            low = middle
        else:
            high = middle
        if high - low < 1e-12 * max(1.0, high):
            break
    return 0.5 * (low + high)


@dataclass(frozen=True)
class Spread:
    """A metric over the successful seeds of one grid point."""

    count: int
    mean: float | None
    std: float | None          # sample standard deviation (ddof 1)
    ci_low: float | None       # mean -+ t(0.975, n-1) std / sqrt(n)
    ci_high: float | None


def spread(values: list[float], confidence: float = CONFIDENCE) -> Spread:
    """Mean, sample std and the two-sided Student-t interval of the mean; with one
    value the mean alone, with none nothing."""
    count = len(values)
    if count == 0:
        return Spread(0, None, None, None, None)
    mean = statistics.fmean(values)
    if count == 1:
        return Spread(1, mean, None, None, None)
    std = statistics.stdev(values)
    half = t_quantile(0.5 + confidence / 2.0, count - 1) * std / math.sqrt(count)
    return Spread(count, mean, std, mean - half, mean + half)
