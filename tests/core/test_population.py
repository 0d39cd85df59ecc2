"""(mu+1)-online, mEDEA and the island model's proposals: the rules of SPEC section 7."""

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from embevo.core import MEDEA, MuPlusOneOnline, RestartOnline
from embevo.core.island import propose


@settings(max_examples=50, deadline=None)
@given(
    fitnesses=st.lists(st.floats(-50, 50), min_size=6, max_size=80),
    seed=st.integers(0, 2**32),
    mu=st.integers(2, 6),
)
def test_mu_plus_one_rules(fitnesses, seed, mu):
    algo = MuPlusOneOnline(seed=seed, mu=mu, rho=0.3)
    for slot, f in enumerate(fitnesses):
        before = algo.population
        sigma = algo.sigma
        genome = algo.ask()
        kind = algo.candidate_kind
        event = algo.tell(f)
        after = algo.population
        if slot < mu:  # the initial members are evaluated first, in order
            assert kind == "initial" and event == "initial"
            assert genome == before[slot][0] and after[slot][1] == f
            continue
        if kind == "reevaluation":
            member = [g for g, _ in before].index(genome)
            assert event == "reevaluated"
            assert after[member][1] == pytest.approx((before[member][1] + f) / 2)
            assert algo.sigma == sigma
        else:
            assert kind == "challenger"
            worst = min(range(mu), key=lambda i: (before[i][1], i))
            if f > before[worst][1]:  # replaces the worst iff strictly better
                assert event == "adopted" and after[worst] == (genome, f)
                assert algo.sigma == algo.sigma_min
            else:
                assert event == "rejected" and after == before
                assert algo.sigma == min(2 * sigma, algo.sigma_max)
        assert all(algo.gene_min <= g <= algo.gene_max for g in genome)
        best = max(f for _, f in after)
        assert algo.champion_fitness == best


def test_mu_plus_one_offspring_is_the_mean_of_two_parents_plus_noise():
    # With a tiny sigma, each offspring lies near the midpoint of two members.
    algo = MuPlusOneOnline(seed=3, mu=4, rho=0.0, sigma_init=1e-6, sigma_min=1e-6, sigma_max=1e-6)
    for _ in range(4):
        algo.ask()
        algo.tell(0.0)
    members = [g for g, _ in algo.population]
    for _ in range(30):
        child = algo.ask()
        midpoints = [
            [(a + b) / 2 for a, b in zip(p, q, strict=True)] for p in members for q in members
        ]
        assert (
            min(max(abs(c - m) for c, m in zip(child, mid, strict=True)) for mid in midpoints)
            < 1e-4
        )
        algo.tell(-1.0)


def test_mu_plus_one_reevaluates_with_probability_rho():
    algo = MuPlusOneOnline(seed=4, rho=0.2)
    kinds = []
    for _ in range(4000):
        algo.ask()
        kinds.append(algo.candidate_kind)
        algo.tell(0.0)
    n = kinds[5:].count("reevaluation")
    assert stats.binomtest(n, len(kinds) - 5, 0.2).pvalue > 1e-3


def test_mu_plus_one_resumes_exactly_after_any_slot():
    def run(algo, slots):
        return [(algo.ask(), algo.tell(sum(algo.ask()[:3]))) for _ in range(slots)]

    reference = run(MuPlusOneOnline(seed=9), 40)
    for cut in (0, 3, 5, 17, 39):
        algo = MuPlusOneOnline(seed=9)
        first = run(algo, cut)
        rebuilt = MuPlusOneOnline.from_state_dict(json.loads(json.dumps(algo.state_dict())))
        assert first + run(rebuilt, 40 - cut) == reference


@pytest.mark.parametrize("param,value", [("mu", 1), ("rho", 2.0), ("sigma_init", -1.0)])
def test_mu_plus_one_bad_parameters(param, value):
    with pytest.raises(ValueError, match=param):
        MuPlusOneOnline(**{param: value})


def test_medea_goes_inactive_without_a_genome_and_wakes_on_one():
    robot = MEDEA(seed=1)
    assert robot.ask() is not None and robot.candidate_kind == "initial"
    assert robot.tell(3.0) == "inactive"
    assert robot.ask() is None and robot.broadcast() is None and not robot.active
    assert robot.tell(0.0) == "inactive"  # still nothing heard
    robot.receive(7, [0.5] * 18)
    assert robot.tell(0.0) == "adopted" and robot.last_parent == 7 and robot.active
    genome = robot.ask()
    assert genome != [0.5] * 18 and max(abs(g - 0.5) for g in genome) < 3.0  # a mutated copy
    assert [e.score for e in robot.hall_of_fame] == [3.0]  # inactive slots are no lifetimes


def test_medea_picks_a_received_genome_uniformly():
    counts = {0: 0, 1: 0, 2: 0}
    robot = MEDEA(seed=2)
    for _ in range(3000):
        for sender in counts:
            robot.receive(sender, [float(sender)] * 18)
        robot.tell(0.0)
        counts[robot.last_parent] += 1
    assert stats.chisquare(list(counts.values())).pvalue > 1e-3


def test_medea_state_round_trip():
    robot = MEDEA(seed=5)
    robot.tell(1.0)
    robot.receive(2, [0.1] * 18)
    rebuilt = MEDEA.from_state_dict(json.loads(json.dumps(robot.state_dict())))
    assert rebuilt.tell(0.0) == robot.tell(0.0) and rebuilt.ask() == robot.ask()


@pytest.mark.parametrize("cls", [RestartOnline, MuPlusOneOnline])
def test_a_proposal_is_the_next_challenger_clipped_and_checkpointed(cls):
    algo = cls(seed=6, **({"p_reevaluate": 0.0} if cls is RestartOnline else {"rho": 0.0}))
    while algo.champion_fitness is None or (cls is MuPlusOneOnline and algo.slots < algo.mu):
        algo.ask()
        algo.tell(0.0)
    propose(algo, [9.0] + [0.25] * 17)
    rebuilt = cls.from_state_dict(json.loads(json.dumps(algo.state_dict())))
    for a in (algo, rebuilt):
        assert a.ask() == [4.0] + [0.25] * 17 and a.candidate_kind == "migrant"
        assert a.tell(100.0) == "adopted" and a.champion == [4.0] + [0.25] * 17
        a.ask()
        assert a.candidate_kind == "challenger"  # used once
    with pytest.raises(ValueError, match="n_genes"):
        propose(algo, [0.0] * 3)


@pytest.mark.parametrize("cls", [RestartOnline, MuPlusOneOnline])
@pytest.mark.parametrize("fitness", [100.0, -100.0])  # adopted, rejected
def test_a_migrant_leaves_sigma_alone(cls, fitness):
    algo = cls(seed=7, **({"p_reevaluate": 0.0} if cls is RestartOnline else {"rho": 0.0}))
    for _ in range(algo.mu if cls is MuPlusOneOnline else 1):
        algo.ask()
        algo.tell(0.0)
    algo.ask()
    algo.tell(-50.0)  # a rejected challenger: sigma doubles from sigma_init
    sigma = algo.sigma
    assert sigma == 2.0 * algo.sigma_init
    propose(algo, [0.5] * 18)
    algo.ask()
    assert algo.candidate_kind == "migrant"
    assert algo.tell(fitness) == ("adopted" if fitness > 0 else "rejected")
    assert algo.sigma == sigma


def test_a_mu_plus_one_checkpoint_with_a_pending_migrant_loads():
    algo = MuPlusOneOnline(seed=8, rho=0.0)
    for _ in range(algo.mu):
        algo.ask()
        algo.tell(0.0)
    propose(algo, [0.5] * 18)
    assert algo.ask() == [0.5] * 18 and algo.candidate_kind == "migrant"
    rebuilt = MuPlusOneOnline.from_state_dict(json.loads(json.dumps(algo.state_dict())))
    assert rebuilt.candidate_kind == "migrant"
    assert rebuilt.tell(3.0) == algo.tell(3.0) == "adopted"
    assert rebuilt.ask() == algo.ask() and rebuilt.sigma == algo.sigma


def test_a_medea_lifetime_that_hears_nobody_ends_inactive():
    robot = MEDEA(seed=9)
    robot.ask()
    assert robot.tell(1.0) == "inactive"  # nobody in range: the robot stops
    robot.receive(3, [0.2] * 18)
    assert robot.tell(0.0) == "adopted"  # while inactive: no new entry
    robot.receive(4, [0.3] * 18)
    assert robot.tell(2.0) == "adopted"
    assert sorted((e.adopted_at, e.ended_by) for e in robot.hall_of_fame) == [
        (0, "inactive"),
        (2, "replaced"),
    ]
