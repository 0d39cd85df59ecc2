"""The SPEC's invariants of (1+1)-online and (1+1)-restart-online, checked on random runs."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from embevo.core import OnePlusOneOnline, RestartOnline

ALGORITHMS = [OnePlusOneOnline, RestartOnline]

fitness_lists = st.lists(
    st.floats(min_value=-100.0, max_value=100.0, allow_nan=False), min_size=1, max_size=80
)


def run(algo, fitnesses):
    """Drive `algo` with the given fitnesses, yielding after each slot what it was before."""
    for f in fitnesses:
        before = {
            "champion": algo.champion,
            "champion_fitness": algo.champion_fitness,
            "sigma": algo.sigma,
            "reevaluations": algo.reevaluations,
        }
        genome = algo.ask()
        kind = algo.candidate_kind
        event = algo.tell(f)
        yield before, kind, genome, f, event


@pytest.mark.parametrize("cls", ALGORITHMS)
@settings(max_examples=60, deadline=None)
@given(
    fitnesses=fitness_lists,
    seed=st.integers(0, 2**40),
    reevaluation=st.sampled_from(["overwrite", "average"]),
)
def test_slot_rules(cls, fitnesses, seed, reevaluation):
    algo = cls(seed=seed, reevaluation=reevaluation, p_reevaluate=0.3)
    reign_scores = []  # the fitnesses of the current reign
    for before, kind, genome, f, event in run(algo, fitnesses):
        if kind == "initial":
            assert event == "initial"
            assert before["champion_fitness"] is None and genome == before["champion"]
            assert algo.champion_fitness == f and algo.reevaluations == 0
            reign_scores = [f]
        elif kind == "reevaluation":
            assert genome == before["champion"]
            reign_scores.append(f)
            if event == "restart":
                assert isinstance(algo, RestartOnline)
                assert before["reevaluations"] + 1 == algo.restart_after
                assert algo.champion_fitness is None and algo.reevaluations == 0
                assert algo.sigma == algo.sigma_init
                assert algo.champion != before["champion"]
            else:
                assert event == "reevaluated"
                assert algo.sigma == before["sigma"]  # a re-evaluation leaves sigma alone
                assert algo.reevaluations == before["reevaluations"] + 1
                expected = (
                    f if reevaluation == "overwrite" else sum(reign_scores) / len(reign_scores)
                )
                assert algo.champion_fitness == pytest.approx(expected, rel=1e-12, abs=1e-12)
                assert algo.champion == before["champion"]
        else:
            assert kind == "challenger" and genome != before["champion"]
            if f > before["champion_fitness"]:  # strictly better, and only then
                assert event == "adopted"
                assert algo.champion == genome and algo.champion_fitness == f
                assert algo.sigma == algo.sigma_min and algo.reevaluations == 0
                reign_scores = [f]
            else:
                assert event == "rejected"
                assert algo.champion == before["champion"]
                assert algo.champion_fitness == before["champion_fitness"]
                assert algo.sigma == min(2 * before["sigma"], algo.sigma_max)
                assert algo.reevaluations == before["reevaluations"]
        assert all(algo.gene_min <= g <= algo.gene_max for g in algo.champion)
        assert all(algo.gene_min <= g <= algo.gene_max for g in genome)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32), restart_after=st.integers(1, 5))
def test_restart_exactly_on_the_nth_reevaluation(seed, restart_after):
    # A constant fitness: no challenger is ever strictly better, so only re-evaluations
    # and rejections happen and the counter climbs to restart_after.
    algo = RestartOnline(seed=seed, restart_after=restart_after, p_reevaluate=0.5)
    counter = 0
    for _ in range(300):
        algo.ask()
        kind = algo.candidate_kind
        event = algo.tell(1.0)
        if kind == "reevaluation":
            counter += 1
            assert (event == "restart") == (counter == restart_after)
            if event == "restart":
                counter = 0
        elif kind == "initial":
            assert counter == 0
    assert algo.restarts >= 1


def test_online_never_restarts():
    algo = OnePlusOneOnline(seed=1, p_reevaluate=0.9)
    events = {algo.tell(0.0) for _ in range(200) if algo.ask()}
    assert "restart" not in events and algo.restarts == 0 and algo.reevaluations > 7


@pytest.mark.parametrize("cls", ALGORITHMS)
@settings(max_examples=40, deadline=None)
@given(fitnesses=fitness_lists, seed=st.integers(0, 2**32))
def test_hall_of_fame_scores_are_the_sums_of_each_reign(cls, fitnesses, seed):
    algo = (
        cls(seed=seed, p_reevaluate=0.4, restart_after=2)
        if cls is RestartOnline
        else cls(seed=seed, p_reevaluate=0.4)
    )
    reigns = []  # [adopted_at, [fitnesses], ended_by]
    for slot, (_, kind, _, f, event) in enumerate(run(algo, fitnesses)):
        if event in ("initial", "adopted"):
            if reigns and reigns[-1][2] is None:
                reigns[-1][2] = "replaced"
            reigns.append([slot, [f], None])
        elif kind == "reevaluation":
            reigns[-1][1].append(f)
            if event == "restart":
                reigns[-1][2] = "restart"
    algo.finish()
    if reigns and reigns[-1][2] is None:
        reigns[-1][2] = "end"
    expected = sorted(((-sum(fs), at, len(fs), why) for at, fs, why in reigns))
    got = [(-e.score, e.adopted_at, e.evaluations, e.ended_by) for e in algo.hall_of_fame]
    assert len(got) == len(expected)
    for (gs, ga, gn, gw), (es, ea, en, ew) in zip(got, expected, strict=True):
        assert (ga, gn, gw) == (ea, en, ew)
        assert gs == pytest.approx(es, rel=1e-12, abs=1e-9)


@settings(max_examples=30, deadline=None)
@given(
    fitnesses=st.lists(st.floats(-10, 10), min_size=20, max_size=120),
    k=st.integers(1, 6),
    seed=st.integers(0, 99),
)
def test_bounded_hall_of_fame_keeps_the_best_k(fitnesses, k, seed):
    unbounded = RestartOnline(seed=seed, restart_after=2)
    bounded = RestartOnline(seed=seed, restart_after=2, hall_of_fame_size=k)
    for f in fitnesses:
        assert unbounded.ask() == bounded.ask()
        assert unbounded.tell(f) == bounded.tell(f)
    unbounded.finish()
    bounded.finish()
    best = [(e.score, e.adopted_at) for e in unbounded.hall_of_fame[:k]]
    assert [(e.score, e.adopted_at) for e in bounded.hall_of_fame] == best
    assert len(bounded.hall_of_fame) == min(k, len(unbounded.hall_of_fame))


@pytest.mark.parametrize("bounds", ["bounce", "clip"])
def test_genes_stay_in_bounds_with_huge_steps(bounds):
    algo = OnePlusOneOnline(
        seed=5,
        gene_min=-1.0,
        gene_max=1.0,
        sigma_init=40.0,
        sigma_max=40.0,
        bounds=bounds,
        p_reevaluate=0.0,
    )
    algo.ask()
    algo.tell(0.0)
    for _ in range(200):
        genome = algo.ask()
        assert all(-1.0 <= g <= 1.0 for g in genome)
        algo.tell(-1.0)


def test_bounce_reflects_instead_of_clipping():
    algo = OnePlusOneOnline(seed=5, n_genes=2000, sigma_init=4.0, p_reevaluate=0.0)
    algo.ask()
    algo.tell(0.0)
    genome = algo.ask()
    # Reflection spreads the out-of-range mass back inside; clipping would pile it on the bounds.
    assert not any(g in (-4.0, 4.0) for g in genome)
    clipped = OnePlusOneOnline(
        seed=5, n_genes=2000, sigma_init=4.0, p_reevaluate=0.0, bounds="clip"
    )
    clipped.ask()
    clipped.tell(0.0)
    assert sum(g in (-4.0, 4.0) for g in clipped.ask()) > 100


def test_ask_is_idempotent_until_tell():
    algo = RestartOnline(seed=3)
    assert algo.ask() == algo.ask()
    algo.tell(0.5)
    first = algo.ask()
    assert algo.ask() == first


def test_tell_without_ask_raises():
    with pytest.raises(RuntimeError, match="without a pending ask"):
        RestartOnline().tell(1.0)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "1.0", None, True])
def test_bad_fitness_is_refused_and_changes_nothing(bad):
    algo = RestartOnline(seed=4)
    algo.ask()
    algo.tell(1.0)
    genome = algo.ask()
    before = algo.state_dict()
    with pytest.raises(ValueError, match="fitness"):
        algo.tell(bad)
    assert algo.state_dict() == before
    assert algo.ask() == genome


@pytest.mark.parametrize(
    "param,value",
    [
        ("n_genes", 0),
        ("n_genes", 2.5),
        ("seed", -1),
        ("gene_min", 5.0),
        ("sigma_min", 0.0),
        ("sigma_max", 0.001),
        ("sigma_init", 10.0),
        ("p_reevaluate", 1.5),
        ("p_reevaluate", math.nan),
        ("reevaluation", "median"),
        ("bounds", "wrap"),
        ("hall_of_fame_size", 0),
        ("restart_after", 0),
        ("restart_sigma", "max"),
    ],
)
def test_invalid_parameters_name_themselves(param, value):
    with pytest.raises(ValueError, match=param):
        RestartOnline(**{param: value})


def test_defaults_follow_the_spec():
    algo = RestartOnline()
    assert algo.get_params() == {
        "n_genes": 18,
        "seed": 0,
        "gene_min": -4.0,
        "gene_max": 4.0,
        "sigma_init": 1.0,
        "sigma_min": 0.01,
        "sigma_max": 4.0,
        "p_reevaluate": 0.2,
        "reevaluation": "overwrite",
        "bounds": "bounce",
        "hall_of_fame_size": None,
        "restart_after": 7,
        "restart_sigma": "init",
    }
    rebuilt = RestartOnline(**algo.get_params())
    assert rebuilt.champion == algo.champion


def test_restart_sigma_min_option():
    algo = RestartOnline(seed=2, restart_after=1, p_reevaluate=1.0, restart_sigma="min")
    algo.ask()
    algo.tell(0.0)
    algo.ask()
    assert algo.tell(0.0) == "restart"
    assert algo.sigma == algo.sigma_min
