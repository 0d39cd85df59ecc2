"""The compiled twin of (1+1)-online and (1+1)-restart-online against the core, slot by slot:
the same genomes asked, events, sigma, champion, random stream and hall of fame, and the
same experiment results whichever path runs a batch."""

import math
import sqlite3

import numpy as np
import pytest
from test_runs import SMALL, results

from embevo.core.online import OnePlusOneOnline, RestartOnline
from embevo.core.population import MuPlusOneOnline
from embevo.experiment import batches
from embevo.experiment.compiled_core import EVENTS, KINDS, CompiledAlgorithms, covers, slot_rows
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment

# Every parameter that changes a decision: the re-evaluation rule, the bounds, a bounded
# hall of fame, both restart step sizes, and a step size so large that a gene is reflected
# more than 1000 times (reflect's closed form).
CASES = [
    (OnePlusOneOnline, {}),
    (OnePlusOneOnline, {"reevaluation": "average", "bounds": "clip", "p_reevaluate": 0.5}),
    (OnePlusOneOnline, {"sigma_init": 2e4, "sigma_max": 1e5, "hall_of_fame_size": 2}),
    (RestartOnline, {"restart_after": 2}),
    (RestartOnline, {"restart_after": 3, "restart_sigma": "min", "reevaluation": "average"}),
    (RestartOnline, {"restart_after": 1, "hall_of_fame_size": 3, "bounds": "clip"}),
]


def side_by_side(algos, slots, seed, take_every=7, merged=False):
    """Run the core algorithms and their twin on the same fitnesses; assert they agree
    after every slot (with `merged`, the twin asks the next genomes in its tell, and the
    core asks too before the states are compared). Fitnesses are coarse, so that ties (a
    challenger as good as the champion, which the core rejects) happen."""
    twin = CompiledAlgorithms([type(a).from_state_dict(a.state_dict()) for a in algos])
    runs = [twin.run(b) for b in range(len(algos))]
    noise = np.random.default_rng(seed)
    rows_f, rows_i = twin.new_rows(slots)
    events = set()
    asked = twin.ask()
    for t in range(slots):
        if not merged:
            asked = twin.ask()
        for b, algo in enumerate(algos):
            assert asked[b].tolist() == algo.ask(), (t, b)
        kinds = [a.candidate_kind for a in algos]
        fitness = np.round(noise.random(len(algos)) * 4.0) / 4.0
        more = merged and t + 1 < slots
        asked = twin.tell(fitness, rows_f, rows_i, t, more)
        for b, algo in enumerate(algos):
            event = algo.tell(float(fitness[b]))
            events.add(event)
            row = slot_rows(7, 0, rows_f[b], rows_i[b])[t]
            assert row == (7, t, kinds[b], fitness[b], event, algo.champion_fitness, algo.sigma,
                           algo.reevaluations)  # fmt: skip
            if more:
                algo.ask()
            assert twin.state_dict(b) == algo.state_dict(), (t, b)
            if t % take_every == take_every - 1:
                assert closed_entries(runs[b].take_closed()) == closed_entries(algo.take_closed())
    for b, algo in enumerate(algos):
        algo.finish()
        runs[b].finish()
        assert runs[b].state_dict() == algo.state_dict()
        assert closed_entries(runs[b].take_closed()) == closed_entries(algo.take_closed())
    return events


def closed_entries(entries):
    return [(list(e.genome), e.score, e.evaluations, e.adopted_at, e.ended_by) for e in entries]


@pytest.mark.parametrize("seed", [0, 1, 2009])
def test_the_twin_is_the_core_slot_by_slot(seed):
    algos = [cls(seed=seed + k, n_genes=5 + k, **params) for k, (cls, params) in enumerate(CASES)]
    # one twin per genome length, as a batch has one
    events = set()
    for algo in algos:
        events |= side_by_side([algo], 150, seed)
    assert events == set(EVENTS)


@pytest.mark.parametrize("merged", [False, True])
def test_a_batch_of_runs_goes_as_each_alone(merged):
    algos = [cls(seed=3 + k, **params) for k, (cls, params) in enumerate(CASES)]
    events = side_by_side(algos, 200, 11, take_every=10, merged=merged)  # asserts each slot
    assert events == set(EVENTS)  # the batch went through every kind of slot


def test_more_closed_reigns_than_the_first_buffer_holds():
    """Told slot after slot with nothing taken, a run closes more reigns than its first
    buffer holds (64): none is lost."""
    core = RestartOnline(seed=8, restart_after=1)
    twin = CompiledAlgorithms([RestartOnline(seed=8, restart_after=1)])
    rows_f, rows_i = twin.new_rows(400)
    asked = twin.ask()
    for t in range(400):
        assert asked[0].tolist() == core.ask()
        asked = twin.tell(np.array([t % 3 / 2.0]), rows_f, rows_i, t, True)
        core.tell(t % 3 / 2.0)
    taken = closed_entries(twin.run(0).take_closed())
    assert len(taken) > 100 and taken == closed_entries(core.take_closed())


def test_the_twin_goes_on_from_any_state():
    """Built from a run stopped between ask and tell (a pending challenger, the generator's
    spare Gaussian cached, entries not yet taken), it goes on as the core does; its state
    is a core checkpoint that the core rebuilds."""
    core = RestartOnline(seed=4, n_genes=7, restart_after=2)
    noise = np.random.default_rng(4)
    for _ in range(41):
        core.ask()
        core.tell(float(noise.random()))
    while core.ask() is not None and core.candidate_kind != "challenger":
        core.tell(float(noise.random()))
    state = core.state_dict()
    assert state["pending_kind"] == "challenger" and state["hall_of_fame"]
    twin = CompiledAlgorithms([RestartOnline.from_state_dict(state)])
    assert twin.state_dict(0) == state
    side_by_side([RestartOnline.from_state_dict(state)], 60, 5)
    rebuilt = RestartOnline.from_state_dict(twin.state_dict(0))
    assert rebuilt.state_dict() == state


def test_a_fitness_that_is_not_finite_is_refused_and_changes_nothing():
    twin = CompiledAlgorithms([OnePlusOneOnline(seed=1), OnePlusOneOnline(seed=2)])
    twin.ask()
    before = [twin.state_dict(b) for b in range(2)]
    rows_f, rows_i = twin.new_rows(1)
    with pytest.raises(ValueError, match="fitness must be a finite number, got nan"):
        twin.tell(np.array([1.0, math.nan]), rows_f, rows_i, 0, True)
    assert [twin.state_dict(b) for b in range(2)] == before


def test_the_twin_covers_only_the_core_one_plus_one_algorithms():
    class Tuned(OnePlusOneOnline):
        pass

    assert covers(OnePlusOneOnline()) and covers(RestartOnline())
    assert not covers(Tuned()) and not covers(MuPlusOneOnline())
    island = OnePlusOneOnline()
    island._proposal = [0.0] * island.n_genes  # a migrant pending (island model)
    assert not covers(island)
    assert KINDS[1:] == ("initial", "reevaluation", "challenger")


@pytest.mark.parametrize("noise", [0.0, 0.05])
def test_an_experiment_gives_the_same_results_on_either_path(tmp_path, monkeypatch, noise):
    """A batch mixing twinned runs and a run of another algorithm (mu+1), with a bounded
    hall of fame: every table is the same as with the core alone."""
    algorithms = {
        **SMALL["algorithms"],
        "average": {"type": "online", "reevaluation": "average", "hall_of_fame_size": 2},
        "mu": {"type": "mu-plus-one"},
    }
    config = validate(
        {**SMALL, "algorithms": algorithms, "sensor_noise": noise, "checkpoint_every": 7}
    )
    for name, compiled in (("twin", True), ("core", False)):
        monkeypatch.setattr(batches.IndependentBatch, "compiled", compiled)
        with new_experiment(tmp_path / name, config) as store:
            execute(store)
    assert results(tmp_path / "twin") == results(tmp_path / "core")
    for table in ("checkpoints", "slots"):
        query = f"SELECT * FROM {table} ORDER BY run_id, slot"
        twin, core = (sqlite3.connect(tmp_path / n / "results.sqlite") for n in ("twin", "core"))
        assert twin.execute(query).fetchall() == core.execute(query).fetchall()


def test_a_reflected_gene_is_the_cores():
    """Every reflection, the closed form beyond 1000 of them (both signs) included."""
    from embevo.core.rng import reflect
    from embevo.experiment.compiled_core import _reflect

    noise = np.random.default_rng(1)
    xs = [*noise.normal(0, 1e5, 500), *noise.normal(0, 30, 500), -1e300, 1e300, -4.0, 4.0]
    assert [_reflect(float(x), -4.0, 4.0) for x in xs] == [reflect(float(x), -4.0, 4.0) for x in xs]
    assert sum(abs(x) > 8000 for x in xs) > 300  # the closed form, often
