"""The compiled cutoff rules give the numbers of the array code (`selection.select`,
`Weighed`) bit for bit, in resamples with runs drawn 0 to 4 times and scores tied."""

import numpy as np

from embevo.analysis import selection as sel
from embevo.analysis.resampled_rules import cutoff_statistics


def _random_runs(rng, n_runs):
    """Runs of random sizes (one may be empty), scores with ties, some values missing."""
    runs = []
    for _ in range(n_runs):
        size = int(rng.integers(0, 12))
        scores = sorted(rng.integers(0, 20, size).tolist(), reverse=True)
        values = [None if rng.random() < 0.2 else float(rng.integers(0, 8)) for _ in scores]
        runs.append({"scores": scores, "values": values, "final": None})
    return sel.Runs.from_summary(runs)


def test_the_compiled_cutoff_rules_equal_the_array_code():
    rng = np.random.default_rng(11)
    nan_rows = 0
    for _ in range(40):
        base, chal = _random_runs(rng, 6), _random_runs(rng, 5)
        cb = rng.multinomial(base.n_runs, np.full(base.n_runs, 1 / base.n_runs), size=30)
        cc = rng.multinomial(chal.n_runs, np.full(chal.n_runs, 1 / chal.n_runs), size=30)
        for rule, top in [("paper", 5), ("paper", 0), ("fraction:0.3", 0), ("fraction", 0)]:
            b, c = sel.select(base, rule, cb, top), sel.select(chal, rule, cc, top)
            with np.errstate(invalid="ignore"):
                want_effect, want_a12 = c.median() - b.median(), b.a12(c)
            cut_b = sel.rule_cutoff(base, rule, cb, top)
            cut_c = sel.rule_cutoff(chal, rule, cc, top)
            effect, a12 = cutoff_statistics(base, chal, cut_b, cut_c, cb, cc)
            assert np.array_equal(effect, want_effect, equal_nan=True)
            assert np.array_equal(a12, want_a12, equal_nan=True)
            nan_rows += int(np.isnan(a12).sum())
    assert nan_rows  # empty resamples were among the cases
