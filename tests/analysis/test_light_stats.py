"""light_stats gives scipy.stats' numbers bit for bit (the report's p-values and quantiles
are the same floats as before), and the density curve to rounding."""

import numpy as np
import pytest
from scipy import stats

from embevo.analysis import light_stats


def _samples(rng: np.random.Generator, n: int, ties: bool) -> np.ndarray:
    values = rng.normal(30.0, 8.0, n)
    return np.round(values, 0) if ties else values


@pytest.mark.parametrize("ties", [False, True])
def test_mann_whitney_p_is_scipys(ties: bool) -> None:
    rng = np.random.default_rng(7)
    for _ in range(300):
        n1, n2 = rng.integers(1, 70, 2)
        x, y = _samples(rng, n1, ties), _samples(rng, n2, ties) + rng.normal(0, 3)
        expected = float(stats.mannwhitneyu(x, y).pvalue)
        assert light_stats.mann_whitney_p(list(x), list(y)) == expected, (n1, n2)


def test_mann_whitney_p_edge_cases_are_scipys() -> None:
    same = [5.0] * 12
    cases = [
        (same, same),  # every value tied: no spread
        ([1.0] * 20, [2.0] * 20),
        ([1.0, float("nan"), 3.0] * 4, [2.0] * 12),
        (list(range(9)), list(range(9, 18))),  # all of y above x
        ([0.5, 1.5, 2.5], [1.0, 2.0, 3.0]),  # small, no ties: SciPy's exact distribution
    ]
    for x, y in cases:
        got = light_stats.mann_whitney_p(x, y)
        expected = float(stats.mannwhitneyu(x, y).pvalue)
        assert got == expected or (np.isnan(got) and np.isnan(expected)), (x, y)


def test_quantiles_are_scipys() -> None:
    for q in (0.5, 0.8, 0.95, 0.975, 0.9995, 1 - 1e-9, 0.01):
        assert light_stats.normal_ppf(q) == float(stats.norm.ppf(q))
        for df in (1, 2, 4, 9, 29, 120):
            assert light_stats.t_ppf(q, df) == float(stats.t.ppf(q, df))
    for x in (-8.0, -1.96, 0.0, 0.3, 2.5, 40.0):
        assert light_stats.normal_cdf(x) == float(stats.norm.cdf(x))


def test_gaussian_density_is_scipys_curve() -> None:
    rng = np.random.default_rng(3)
    values = rng.normal(40.0, 9.0, 150)
    grid = np.linspace(values.min(), values.max(), 200)
    expected = stats.gaussian_kde(values)(grid)
    np.testing.assert_allclose(light_stats.gaussian_density(values, grid), expected, rtol=1e-12)
