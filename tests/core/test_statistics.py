"""Statistical checks: mutation steps are N(0, sigma), re-evaluations come with p_reevaluate."""

import json

import numpy as np
from scipy import stats

from embevo.core import OnePlusOneOnline, Rng


def test_mutation_steps_are_gaussian_with_sigma():
    sigma = 0.3
    algo = OnePlusOneOnline(
        seed=11,
        n_genes=18,
        gene_min=-100.0,
        gene_max=100.0,
        sigma_init=sigma,
        sigma_max=sigma,
        p_reevaluate=0.0,
    )
    algo.ask()
    algo.tell(0.0)  # the champion, now fixed: every challenger will be rejected
    champion = np.array(algo.champion)
    steps = []
    for _ in range(400):
        steps.append(np.array(algo.ask()) - champion)
        algo.tell(-1.0)
    steps = np.concatenate(steps) / sigma
    assert stats.kstest(steps, "norm").pvalue > 1e-3
    assert abs(steps.mean()) < 0.05 and abs(steps.std() - 1.0) < 0.05
    # genes are mutated independently: no correlation between neighbours
    assert abs(np.corrcoef(steps[:-1], steps[1:])[0, 1]) < 0.05


def test_reevaluations_happen_with_probability_p():
    p = 0.2
    algo = OnePlusOneOnline(seed=12, p_reevaluate=p)
    algo.ask()
    algo.tell(0.0)
    kinds = []
    for _ in range(5000):
        algo.ask()
        kinds.append(algo.candidate_kind)
        algo.tell(-1.0)
    n = kinds.count("reevaluation")
    assert stats.binomtest(n, len(kinds), p).pvalue > 1e-3


def test_rng_is_uniform_and_gaussian():
    rng = Rng(7)
    u = np.array([rng.random() for _ in range(20000)])
    assert u.min() >= 0.0 and u.max() < 1.0
    assert stats.kstest(u, "uniform").pvalue > 1e-3
    g = np.array([rng.gauss(2.0, 3.0) for _ in range(20000)])
    assert stats.kstest((g - 2.0) / 3.0, "norm").pvalue > 1e-3


def test_rng_is_deterministic_and_seeds_differ():
    a, b, c = Rng(42), Rng(42), Rng(43)
    xs = [a.next_u32() for _ in range(100)]
    assert xs == [b.next_u32() for _ in range(100)]
    assert xs != [c.next_u32() for _ in range(100)]
    assert all(0 <= x < 2**32 for x in xs)
    # every bit of a large seed counts
    assert Rng(2**64 + 5).next_u32() != Rng(5).next_u32()


def test_rng_state_round_trips_through_json_mid_gaussian_pair():
    a = Rng(9)
    a.gauss()  # leaves a spare Gaussian cached
    b = Rng(0)
    b.set_state(json.loads(json.dumps(a.get_state())))
    assert [a.gauss() for _ in range(5)] == [b.gauss() for _ in range(5)]
    assert [a.random() for _ in range(5)] == [b.random() for _ in range(5)]


def test_rng_known_values():
    # Pinned so that a change of the stream (which would change every seeded run) is seen.
    rng = Rng(0)
    first = [rng.next_u32() for _ in range(3)]
    assert first == [1763473689, 1963459212, 1699289891]
