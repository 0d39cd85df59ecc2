"""The algorithm contract: every shipped algorithm follows `embevo.contract.Algorithm`,
returns only the named events, and hands over its closed entries with `take_closed()`."""

from __future__ import annotations

import pytest

from embevo import contract
from embevo.core.registry import ALGORITHMS
from embevo.experiment.algorithms import External

HILL = "plugin_algos:Hill"


def _toy_fitness(genome, slot):
    return -sum((g - 0.5) ** 2 for g in genome) + 0.001 * (slot % 7)


def _drive(algo, slots, drain_every=None):
    """Run `algo` for `slots`; returns its events, genomes and the entries taken."""
    events, genomes, taken = [], [], []
    for slot in range(slots):
        genome = algo.ask()
        genomes.append(None if genome is None else list(genome))
        if genome is None:  # mEDEA, inactive: hears a genome and goes on
            algo.receive(1, [0.1] * algo.n_genes)
        events.append(algo.tell(0.0 if genome is None else _toy_fitness(genome, slot)))
        if drain_every and slot % drain_every == 0:
            taken += algo.take_closed()
    algo.finish()
    if drain_every:
        taken += algo.take_closed()
    return events, genomes, taken


def _make(name, **params):
    if name == "external":
        return External(HILL, {}, n_genes=4, seed=3, slots=60)
    extra = {"restart_after": 2} if name == "restart" else {}
    return ALGORITHMS[name](n_genes=4, seed=3, **extra, **params)


NAMES = [*ALGORITHMS, "external"]


@pytest.mark.parametrize("name", NAMES)
def test_every_shipped_algorithm_follows_the_protocol(name):
    algo = _make(name)
    assert isinstance(algo, contract.Algorithm)
    events, _, _ = _drive(algo, 60)
    allowed = contract.EVENTS if name == "external" else contract.CORE_EVENTS
    assert set(events) <= set(allowed)
    assert algo.candidate_kind in (None, *contract.KINDS)
    assert {e.ended_by for e in algo.hall_of_fame} <= set(contract.ENDED_BY)


@pytest.mark.parametrize("name", NAMES)
def test_take_closed_hands_over_every_closed_entry_once_and_changes_nothing(name):
    kept = _make(name)
    drained = _make(name)
    events, genomes, _ = _drive(kept, 60)
    events2, genomes2, taken = _drive(drained, 60, drain_every=5)
    assert (events2, genomes2) == (events, genomes)  # draining does not change the run
    everything = kept.take_closed()
    assert everything  # entries closed, not yet taken
    assert kept.take_closed() == [] and drained.take_closed() == []  # taken once
    key = sorted((e.adopted_at, e.score, e.evaluations, e.ended_by) for e in everything)
    assert sorted((e.adopted_at, e.score, e.evaluations, e.ended_by) for e in taken) == key
    assert all(e.ended_by in contract.ENDED_BY for e in taken)


def test_a_bounded_hall_hands_over_its_kept_entries():
    algo = ALGORITHMS["restart"](n_genes=4, seed=5, restart_after=1, hall_of_fame_size=2)
    _drive(algo, 80)
    taken = algo.take_closed()
    assert 0 < len(taken) <= 2
    assert [e.score for e in taken] == sorted((e.score for e in taken), reverse=True)


@pytest.mark.parametrize("name", ["online", "restart", "external"])
def test_the_analysis_reigns_are_the_algorithms_hall_of_fame(name):
    from embevo.analysis.reigns import reigns

    algo = _make(name)
    rows = []
    for slot in range(120):
        kind = algo.candidate_kind
        fitness = _toy_fitness(algo.ask(), slot)
        rows.append((1, slot, kind, fitness, algo.tell(fitness)))
    algo.finish()
    hall = sorted(algo.hall_of_fame, key=lambda e: e.adopted_at)
    found = reigns(rows)
    assert len(found) == len(hall) > 3
    assert [(r.start, r.reevaluations) for r in found] == [
        (e.adopted_at, e.evaluations - 1) for e in hall
    ]
    # A reign ends where the next begins (after a restart too: a fresh champion follows).
    assert [r.end for r in found] == [*(e.adopted_at for e in hall[1:]), 120]
    if name == "restart":
        assert contract.ENDED_RESTART in {e.ended_by for e in hall}
