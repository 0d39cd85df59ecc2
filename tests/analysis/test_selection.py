"""The selection rules and the run-level statistics, on constructed cases with known answers."""

import os
import subprocess
import sys

import numpy as np
import pytest

from embevo.analysis import selection as sel
from embevo.analysis.claims import (
    bootstrap_rng,
    margins,
    spending_levels,
    validation_claims,
)
from embevo.errors import EmbevoError


def test_the_weighted_median_is_numpys_median_of_the_repeated_sample():
    rng = np.random.default_rng(0)
    values = np.sort(rng.normal(size=40))
    weights = rng.integers(0, 4, size=(50, 40))
    weights[0] = 0  # an empty sample: NaN
    got = sel.weighted_median(values, weights)
    assert np.isnan(got[0])
    for row in range(1, 50):
        assert got[row] == np.median(np.repeat(values, weights[row]))


def test_a12_is_the_share_of_pairs_the_challenger_wins_ties_half():
    base = np.array([1.0, 2.0, 3.0])
    chal = np.array([2.0, 4.0])
    wb, wc = np.array([[1, 1, 1], [2, 0, 1]]), np.array([[1, 1], [1, 0]])
    got = sel.weighted_a12((base, wb), (chal, wc))
    # row 0: 2 beats 1, ties 2, loses to 3 (1.5 of 3); 4 beats all three: 4.5 / 6
    # row 1: base 1, 1, 3; 2 beats both 1s and loses to 3: 2 / 3
    assert got == pytest.approx([4.5 / 6, 2 / 3])


def _runs(scores_values, finals=None):
    """Runs from per-run lists of (score, value) pairs, best score first."""
    runs = []
    for r, pairs in enumerate(scores_values):
        runs.append(
            {
                "scores": [s for s, _ in pairs],
                "values": [v for _, v in pairs],
                "final": None if finals is None else finals[r],
            }
        )
    return sel.Runs.from_summary(runs)


def test_the_rules_select_what_they_say_and_a_resample_redoes_the_selection():
    runs = _runs(
        [[(9, 90.0), (5, 50.0), (1, 10.0)], [(8, 80.0), (7, 70.0), (2, None)]], finals=[2, 0]
    )
    one = np.ones((1, 2), dtype=np.int64)

    def median(rule, counts=one, top=3):
        return sel.weighted_median(*sel.selected(runs, rule, counts, top))[0]

    assert median("paper") == 80.0  # scores 9, 8, 7: values 90, 80, 70
    assert median("all") == 70.0  # 10, 50, 70, 80, 90 (the unvalidated one left out)
    assert median("fraction:0.5") == 80.0  # the best 3 of 6
    assert median("final") == 45.0  # 10 and 80
    assert median("best-per-run") == 85.0  # 90 and 80
    twice_first = np.array([[2, 0]])  # the first run drawn twice: its entries count twice
    assert median("paper", twice_first) == 90.0  # 90, 90, 50
    assert median("best-per-run", twice_first) == 90.0


def _random_runs(rng, n_runs=6):
    """Runs of random sizes (one may be empty), scores with ties, some values missing."""
    runs = []
    for _ in range(n_runs):
        size = int(rng.integers(0, 12))
        scores = sorted(rng.integers(0, 20, size).tolist(), reverse=True)
        values = [None if rng.random() < 0.2 else float(rng.integers(0, 8)) for _ in scores]
        runs.append({"scores": scores, "values": values, "final": None})
    return runs


def _picked_by_hand(runs, rule, counts, top):
    """The values a cutoff rule keeps in one resample, walking the entries best score
    first (each its run's count times), as the paper picks them."""
    order = sorted(
        ((score, r, k) for r, run in enumerate(runs) for k, score in enumerate(run["scores"])),
        key=lambda t: -t[0],
    )
    total = sum(counts[r] * len(run["scores"]) for r, run in enumerate(runs))
    if rule == "paper":
        left = min(total, top) if top else total
    else:
        left = max(int(np.ceil(sel.rule_fraction(rule) * total - 1e-9)), 1)
    picked = []
    for _, r, k in order:
        take = min(counts[r], max(left, 0))
        left -= counts[r]
        if runs[r]["values"][k] is not None:
            picked += [runs[r]["values"][k]] * take
    return picked


def test_the_cutoff_rules_weigh_only_the_entries_some_resample_keeps():
    """`paper` and `fraction` weigh the entries up to the furthest cutoff only: the same
    medians as the selection by hand, in resamples with runs drawn 0 to 4 times."""
    rng = np.random.default_rng(7)
    for _ in range(30):
        runs = _random_runs(rng)
        data = sel.Runs.from_summary(runs)
        counts = rng.multinomial(len(runs), np.full(len(runs), 1 / len(runs)), size=20)
        for rule, top in [("paper", 5), ("paper", 0), ("fraction:0.3", 0), ("fraction", 0)]:
            values, weights = sel.selected(data, rule, counts, top)
            assert np.all(np.diff(values) >= 0)
            got = sel.weighted_median(values, weights)
            for row, c in enumerate(counts):
                picked = _picked_by_hand(runs, rule, c, top)
                assert sorted(np.repeat(values, weights[row])) == sorted(picked)
                assert got[row] == np.median(picked) if picked else np.isnan(got[row])


def test_the_all_rule_in_run_space_gives_the_same_numbers():
    """`AllRule`'s medians and A12 are those of the weights entry by entry, bit for bit."""
    rng = np.random.default_rng(8)
    for _ in range(30):
        base = sel.Runs.from_summary(_random_runs(rng))
        chal = sel.Runs.from_summary(_random_runs(rng, n_runs=5))
        cb = rng.multinomial(base.n_runs, np.full(base.n_runs, 1 / base.n_runs), size=40)
        cc = rng.multinomial(chal.n_runs, np.full(chal.n_runs, 1 / chal.n_runs), size=40)
        b, c = sel.selected(base, "all", cb, 0), sel.selected(chal, "all", cc, 0)
        quick_b, quick_c = sel.AllRule(base), sel.AllRule(chal)
        assert np.array_equal(quick_b.median(cb), sel.weighted_median(*b), equal_nan=True)
        assert np.array_equal(quick_c.median(cc), sel.weighted_median(*c), equal_nan=True)
        with np.errstate(invalid="ignore"):  # a resample of no weight: NaN
            entrywise = sel.weighted_a12(b, c)
        assert np.array_equal(quick_b.a12(cb, quick_c, cc), entrywise, equal_nan=True)


def test_the_compiled_cutoff_rules_equal_the_array_code():
    """`resampled_rules` (paper, fraction) gives the numbers of `select` and `Weighed`
    bit for bit, in resamples with runs drawn 0 to 4 times and scores tied."""
    from embevo.analysis.resampled_rules import cutoff_statistics

    rng = np.random.default_rng(11)
    nan_rows = 0
    for _ in range(40):
        base = sel.Runs.from_summary(_random_runs(rng))
        chal = sel.Runs.from_summary(_random_runs(rng, n_runs=5))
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


def test_selection_rules_are_checked():
    assert sel.parse_selection("paper, fraction:0.25,final") == ["paper", "fraction:0.25", "final"]
    for bad, message in [
        ("paper,nope", "unknown selection rule 'nope'"),
        ("fraction:0", "0 < F <= 1"),
        ("paper,paper", "given twice"),
        ("final:2", "unknown selection rule"),
    ]:
        with pytest.raises(EmbevoError, match=message):
            sel.parse_selection(bad)


def _clustered(rng, rho, effect, seeds=1, runs=14, entries=45):
    """Validation values of `runs` runs per algorithm, `entries` each, with within-run
    correlation `rho` (unit variance); the challenger shifted by `effect`."""
    data = []
    for _ in range(seeds):
        pair = []
        for shift in (0.0, effect):
            values = (
                rng.normal(0, np.sqrt(rho), (runs, 1))
                + rng.normal(0, np.sqrt(1 - rho), (runs, entries))
                + shift
            )
            pair.append(
                _runs([[(float(-k), float(v)) for k, v in enumerate(row)] for row in values])
            )
        data.append(tuple(pair))
    return data


def test_a_seeds_interval_widens_as_the_within_run_correlation_grows():
    widths = []
    for rho in (0.0, 0.2, 0.5):
        data = _clustered(np.random.default_rng(3), rho, 0.0, seeds=4)
        claim = validation_claims(data, rng=bootstrap_rng(1), rules=("all",), resamples=400)
        widths.append(np.mean([s["ci95"][1] - s["ci95"][0] for s in claim["per_seed"]]))
    assert widths[0] < widths[1] < widths[2]
    assert widths[2] > 2 * widths[0]  # sqrt(1 + 44 rho) grows about 4x from 0 to 0.5


def test_margin_to_hold_is_where_the_ci_clears_minus_the_margin():
    claim = {"baseline_median": 20.0, "ci95": [-3.0, 1.0]}
    out = margins(claim)
    assert out["margin_to_hold"] == pytest.approx(0.15)
    assert out["margin_sensitivity"]["0.1"]["verdict"] == "inconclusive"
    assert out["margin_sensitivity"]["0.2"] == {"margin": 4.0, "verdict": "holds"}
    assert margins({"baseline_median": 20.0, "ci95": [0.5, 1.0]})["margin_to_hold"] == 0.0


def test_alpha_spending_spends_at_most_alpha_and_least_at_the_first_look():
    levels = spending_levels([10, 20, 30, 40, 50, 60], 60)
    alphas = [1 - level for level in levels]
    assert sum(alphas) == pytest.approx(0.05, abs=1e-9)
    assert alphas == sorted(alphas) and alphas[0] < 1e-4
    assert spending_levels([60], 60) == pytest.approx([0.95])


def test_the_headline_is_the_first_rule_and_every_rule_has_the_same_margin():
    data = _clustered(np.random.default_rng(4), 0.2, -0.1, seeds=3)
    claim = validation_claims(
        data, rng=bootstrap_rng(2), rules=("all", "best-per-run"), margin_abs=0.5, resamples=200
    )
    assert claim["selection"] == "all" and claim["margin"] == 0.5
    assert claim["effect"] == claim["by_rule"]["all"]["effect"]
    assert list(claim["per_seed"][0]["by_selection"]) == ["all", "best-per-run"]


WARMED_THEN_CALLED = """
import numpy as np
from numba.core import event
from embevo.analysis import selection as sel
from embevo.analysis.resampled_rules import cutoff_statistics, warm

def starts(recorder):
    return sum(1 for _, e in recorder.buffer if e.is_start)

with event.install_recorder("numba:compile") as warming:
    warm()
rng = np.random.default_rng(5)
runs = [
    {"scores": [3.0, 2.0, 1.0], "values": [1.0, None, 2.5], "final": 0},
    {"scores": [5.0, 4.0, 0.5], "values": [0.5, 0.7, 0.1], "final": 1},
]
base = sel.Runs.from_summary(runs)
counts = rng.multinomial(2, [0.5, 0.5], size=8)
with event.install_recorder("numba:compile") as calling:
    for rule in ("paper", "fraction"):
        cut = sel.rule_cutoff(base, rule, counts, 2)
        cutoff_statistics(base, base, cut, cut, counts, counts)
print(starts(warming), starts(calling))
"""


def test_the_install_warm_up_compiles_what_a_report_calls(tmp_path):
    """`python -m embevo.analysis.resampled_rules` (make venv) compiles the signatures a
    reproduce's claims call: from an empty cache, after its `warm()` a real call compiles
    nothing more."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    done = subprocess.run(
        [sys.executable, "-c", WARMED_THEN_CALLED], env=env, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    warming, calling = map(int, done.stdout.split())
    assert warming > 0 and calling == 0
