"""SciPy's numbers for the few statistics a reproduce's report takes, from `scipy.special`
alone: importing `scipy.stats` costs about four times `scipy.special` (its distributions,
`scipy.linalg`, `scipy.optimize`, ...), paid by every report that a Mann-Whitney p, a
quantile or a density curve needed.

Each function does `scipy.stats`' own operations in its own order, so its result is the
same float (tests/analysis/test_light_stats.py compares them bit for bit); where SciPy
would take another path (an exact Mann-Whitney distribution for small samples, NaNs), it
hands over to `scipy.stats` itself.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def mann_whitney_p(x: Sequence[float], y: Sequence[float]) -> float:
    """The two-sided p of `scipy.stats.mannwhitneyu(x, y)` (its defaults: continuity
    correction, method "auto"). Both samples larger than 8, or any tie: the normal
    approximation with the tie correction, as SciPy computes it; else SciPy's exact test."""
    a = np.asarray(x, dtype=np.float64)
    b = np.asarray(y, dtype=np.float64)
    n1, n2 = a.size, b.size
    both = np.concatenate([a, b])
    if n1 == 0 or n2 == 0 or np.isnan(both).any():
        return _scipy_mann_whitney_p(a, b)
    _, inverse, counts = np.unique(both, return_inverse=True, return_counts=True)
    if not (n1 > 8 and n2 > 8) and not (counts > 1).any():
        return _scipy_mann_whitney_p(a, b)  # SciPy's exact distribution
    # average ranks: a group of c equal values from sorted position i has rank i + (c+1)/2
    # (half-integers, exact in floats, as are their sums here)
    starts = np.cumsum(counts) - counts
    ranks = (starts + (counts + 1) / 2.0)[inverse]
    r1 = float(ranks[:n1].sum())
    u1 = r1 - n1 * (n1 + 1) / 2
    u2 = n1 * n2 - u1
    u = max(u1, u2)
    n = n1 + n2
    tie_term = float((counts.astype(np.float64) ** 3 - counts).sum())
    s = math.sqrt(n1 * n2 / 12 * ((n + 1) - tie_term / (n * (n - 1))))
    numerator = u - n1 * n2 / 2
    numerator -= 0.5  # continuity correction
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.float64(numerator) / np.float64(s)
    from scipy.special import ndtr

    p = float(ndtr(-z)) * 2
    return min(max(p, 0.0), 1.0)


def _scipy_mann_whitney_p(a: np.ndarray, b: np.ndarray) -> float:
    from scipy.stats import mannwhitneyu

    return float(mannwhitneyu(a, b).pvalue)


def normal_ppf(q: float) -> float:
    """`scipy.stats.norm.ppf(q)`."""
    from scipy.special import ndtri

    return float(ndtri(q))


def normal_cdf(x: float) -> float:
    """`scipy.stats.norm.cdf(x)`."""
    from scipy.special import ndtr

    return float(ndtr(x))


def t_ppf(q: float, df: float) -> float:
    """`scipy.stats.t.ppf(q, df)`."""
    from scipy.special import stdtrit

    return float(stdtrit(df, q))


def gaussian_density(values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """`scipy.stats.gaussian_kde(values)(grid)` of one-dimensional `values` (Scott's
    bandwidth, equal weights): the same curve, to rounding (for a figure)."""
    values = np.asarray(values, dtype=np.float64)
    n = values.size
    bandwidth = math.sqrt(float(np.cov(values))) * n ** (-1 / 5)
    z = (np.asarray(grid, dtype=np.float64)[:, None] - values[None, :]) / bandwidth
    return np.exp(-0.5 * z * z).sum(axis=1) / (n * bandwidth * math.sqrt(2 * math.pi))
