"""The verdict rules of the claims, on constructed data whose answer is known."""

import numpy as np
import pytest

from embevo.analysis.claims import (
    bootstrap_rng,
    larger_hall_of_fame,
    no_validation_loss,
    public,
    verdict,
)


@pytest.mark.parametrize(
    ("ci", "threshold", "expected"),
    [
        ([1.1, 1.4], 1.0, "holds"),
        ([0.6, 0.9], 1.0, "refuted"),
        ([0.9, 1.1], 1.0, "inconclusive"),
        ([1.0, 1.2], 1.0, "inconclusive"),  # touching is not above
        ([-1.0, 2.0], -2.0, "holds"),
        ([-5.0, -2.5], -2.0, "refuted"),
    ],
)
def test_verdict_compares_the_whole_ci_with_the_threshold(ci, threshold, expected):
    assert verdict(ci, threshold) == expected


def _sizes(data_rng, ratio, seeds=8, runs=14):
    """Hall-of-fame sizes per run: online about 100, restart about `ratio` times that."""
    out = []
    for _ in range(seeds):
        online = data_rng.normal(100, 10, runs).round()
        restart = (data_rng.normal(100, 10, runs) * ratio).round()
        out.append((online.tolist(), restart.tolist()))
    return out


@pytest.mark.parametrize(("ratio", "expected"), [(1.5, "holds"), (0.6, "refuted")])
def test_hall_of_fame_ratio_ci_wholly_on_one_side(ratio, expected):
    claim = larger_hall_of_fame(_sizes(np.random.default_rng(1), ratio), rng=bootstrap_rng(3))
    assert claim["verdict"] == expected
    assert claim["ci95"][0] < claim["ratio_mean"] < claim["ci95"][1]
    assert abs(claim["ratio_mean"] - ratio) < 0.1
    assert claim["of"] == 8
    assert claim["holds_in"] == (8 if expected == "holds" else 0)


def test_equal_halls_of_fame_are_inconclusive():
    claim = larger_hall_of_fame(_sizes(np.random.default_rng(2), 1.0), rng=bootstrap_rng(3))
    assert claim["verdict"] == "inconclusive"
    assert claim["ci95"][0] < 1.0 < claim["ci95"][1]


def test_the_ratio_is_the_mean_of_the_seeds_ratios():
    sizes = [([10, 10], [15, 15]), ([10, 10], [25, 25])]  # ratios 1.5 and 2.5
    claim = larger_hall_of_fame(sizes, rng=bootstrap_rng(0))
    assert claim["ratio_mean"] == pytest.approx(2.0)
    assert [s["ratio"] for s in claim["per_seed"]] == pytest.approx([1.5, 2.5])


def _values(data_rng, shift, seeds=6, entries=300):
    """Validation fitness: online about 20 (so the default margin is about 2), restart shifted."""
    return [
        (
            data_rng.normal(20, 3, entries).tolist(),
            (data_rng.normal(20, 3, entries) + shift).tolist(),
        )
        for _ in range(seeds)
    ]


@pytest.mark.parametrize(
    ("shift", "expected"),
    [
        (0.0, "holds"),  # CI about [-0.5, 0.5], wholly above -2
        (+1.0, "holds"),
        (-6.0, "refuted"),  # CI about [-6.5, -5.5], wholly below -2
        (-2.0, "inconclusive"),  # the CI straddles minus the margin
    ],
)
def test_non_inferiority_against_the_margin(shift, expected):
    claim = no_validation_loss(_values(np.random.default_rng(5), shift), rng=bootstrap_rng(9))
    assert claim["verdict"] == expected
    assert claim["effect"] == pytest.approx(shift, abs=0.6)
    assert claim["ci95"][0] <= claim["effect"] <= claim["ci95"][1]


def test_the_margin_is_a_fraction_of_the_baselines_pooled_median():
    values = [([10.0, 20.0, 30.0], [1.0, 2.0, 3.0]), ([40.0, 50.0], [5.0])]
    claim = no_validation_loss(values, rng=bootstrap_rng(0), margin=0.2)
    assert claim["margin"] == pytest.approx(0.2 * 30.0)  # median of 10, 20, 30, 40, 50
    wide = no_validation_loss(
        _values(np.random.default_rng(5), -2.0), rng=bootstrap_rng(9), margin=0.5
    )
    assert wide["verdict"] == "holds"  # a 10-point margin makes -2 non-inferior


def test_seeds_without_validation_are_left_out_and_counted():
    values = [([1.0, 2.0], [1.5, 2.5]), ([], [1.0]), ([3.0], [3.0])]
    claim = no_validation_loss(values, rng=bootstrap_rng(0))
    assert claim["of"] == 2
    assert claim["per_seed"][1] is None and claim["per_seed"][0]["effect"] == pytest.approx(0.5)
    empty = no_validation_loss([([], [])], rng=bootstrap_rng(0))
    assert empty["verdict"] == "inconclusive" and empty["ci95"] is None


def test_the_bootstrap_is_reproducible_and_uses_the_stream_given():
    values = _values(np.random.default_rng(5), -1.0)
    a = no_validation_loss(values, rng=bootstrap_rng(1))
    b = no_validation_loss(values, rng=bootstrap_rng(1))
    c = no_validation_loss(values, rng=bootstrap_rng(2))
    # The pooled CI is a t interval over the seeds (no resampling); the seeds' own CIs
    # resample their runs from the stream given.
    assert a == b and a["per_seed"][0]["ci95"] != c["per_seed"][0]["ci95"]


def test_public_claims_have_exactly_the_promised_keys():
    claims = {
        "larger_hall_of_fame": larger_hall_of_fame([([1, 2], [2, 3])], rng=bootstrap_rng(0)),
        "no_validation_loss": no_validation_loss([([1.0, 2.0], [2.0])], rng=bootstrap_rng(0)),
    }
    out = public(claims)
    assert set(out["larger_hall_of_fame"]) == {"ratio_mean", "ci95", "holds_in", "of", "verdict"}
    assert set(out["no_validation_loss"]) == {
        "effect",
        "ci95",
        "margin",
        "holds_in",
        "of",
        "verdict",
    }
    assert all(len(c["ci95"]) == 2 for c in out.values())
