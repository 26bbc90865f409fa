"""Chi-square quantiles in plain numpy/math (no scipy), for the NEES consistency bands.

P(a, x), the regularised lower incomplete gamma function, by its series for x < a + 1
and by Lentz's continued fraction of Q = 1 - P otherwise (Press et al., Numerical
Recipes, 3rd ed., section 6.2); the chi-square CDF with k degrees of freedom is
P(k/2, x/2), and its quantile is found by bisection to 1e-12 relative.
"""
from __future__ import annotations

import math


def _gamma_p(a: float, x: float) -> float:
    if x <= 0.0:
        return 0.0
    log_prefix = -x + a * math.log(x) - math.lgamma(a)
    if x < a + 1.0:                                   # series
        term = total = 1.0 / a
        n = a
        for _ in range(100000):
            n += 1.0
            term *= x / n
            total += term
            if abs(term) < abs(total) * 1e-16:
                break
        return total * math.exp(log_prefix)
    tiny = 1e-300                                      # continued fraction for Q
    b = x + 1.0 - a
    c = 1.0 / tiny
    d = 1.0 / b
    h = d
    for i in range(1, 100000):
        an = -i * (i - a)
        b += 2.0
        d = an * d + b
        d = tiny if abs(d) < tiny else d
        c = b + an / c
        c = tiny if abs(c) < tiny else c
        d = 1.0 / d
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-16:
            break
    return 1.0 - math.exp(log_prefix) * h


def chi2_cdf(x: float, dof: float) -> float:
    return _gamma_p(0.5 * dof, 0.5 * x)


def chi2_ppf(p: float, dof: float) -> float:
    """The p-quantile of chi-square with ``dof`` degrees of freedom."""
    lo, hi = 0.0, max(10.0, dof + 20.0 * math.sqrt(2.0 * dof))
    while chi2_cdf(hi, dof) < p:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if chi2_cdf(mid, dof) < p:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12 * hi:
            break
    return 0.5 * (lo + hi)


def nees_band(dim: int, runs: int, confidence: float = 0.95) -> tuple[float, float]:
    """Two-sided band of the average NEES of ``runs`` independent runs of a ``dim``-state
    consistent filter: chi2(runs * dim) / runs (Bar-Shalom, Li & Kirubarajan 2001, 5.4.2)."""
    tail = 0.5 * (1.0 - confidence)
    return (chi2_ppf(tail, runs * dim) / runs, chi2_ppf(1.0 - tail, runs * dim) / runs)


if __name__ == "__main__":
    # Checks against known values (chi2.ppf(0.975, 10) = 20.4832, ppf(0.025, 240) = 198.98...)
    print(chi2_ppf(0.975, 10), chi2_ppf(0.025, 10), chi2_ppf(0.5, 1))
    for n in (12, 13, 26):
        print(n, nees_band(n, 20))
