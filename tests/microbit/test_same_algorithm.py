"""The micro:bit board's algorithm is embevo.core's: on the same scripted fitnesses (a
fitness that depends only on the slot) both take the same decisions slot by slot and hold
the same genomes. Under CPython the board's floats are doubles, so they agree exactly."""

import os
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mb_helpers import board_folder

from embevo.core import OnePlusOneOnline, RestartOnline
from embevo.hil.microbit.link import ENDS, EVENTS, KINDS


@pytest.fixture(scope="module")
def overlays(tmp_path_factory):
    """The board's `load` (step.load), with its modules' folder as the working folder."""
    folder = board_folder(tmp_path_factory.mktemp("board"), minified=False)
    old = os.getcwd()
    os.chdir(folder)
    sys.path.insert(0, str(folder))
    try:
        import step

        yield step
    finally:
        sys.path.remove(str(folder))
        sys.modules.pop("step", None)
        os.chdir(old)


class BoardAlgorithm:
    """The board's algorithm state driven through its own modules, with the core's names."""

    def __init__(self, step, *, seed, restart_after, hall_of_fame_size, params):
        self.load = step.load
        run = step.State()
        run.ni, run.o, run.seed = 8, [0.0, 0.0], seed
        run.hof, run.ra = hall_of_fame_size, restart_after
        self.a = self.load("make")["make"](run, params)
        self.load("rnd")["fresh"](self.a)

    def ask(self):
        return list(self.load("ask")["ask"](self.a))

    def tell(self, fitness):
        return EVENTS[self.load("tell")["tell"](self.a, fitness)]

    def finish(self):
        self.load("hall")["end"](self.a, "n")


fitnesses = st.lists(st.floats(-10.0, 10.0), min_size=1, max_size=60)


@settings(max_examples=25, deadline=None)
@given(
    fits=fitnesses,
    seed=st.integers(0, 2**40),
    restart=st.booleans(),
    reevaluation=st.sampled_from(["overwrite", "average"]),
    bounds=st.sampled_from(["bounce", "clip"]),
    p_reevaluate=st.floats(0.0, 0.9),
    hall=st.sampled_from([None, 1, 3]),
)
def test_same_events_and_genomes_as_the_core(
    overlays, fits, seed, restart, reevaluation, bounds, p_reevaluate, hall
):
    params = {"reevaluation": reevaluation, "bounds": bounds, "p_reevaluate": p_reevaluate}
    core = (
        RestartOnline(seed=seed, restart_after=2, hall_of_fame_size=hall, **params)
        if restart
        else OnePlusOneOnline(seed=seed, hall_of_fame_size=hall, **params)
    )
    board = BoardAlgorithm(
        overlays,
        seed=seed,
        restart_after=2 if restart else None,
        hall_of_fame_size=hall,
        params=params,
    )
    for slot, f in enumerate(fits):
        assert board.ask() == core.ask(), f"slot {slot}"
        assert KINDS[board.a.kind] == core.candidate_kind
        assert board.tell(f) == core.tell(f), f"slot {slot}"
        assert board.a.sigma == core.sigma
        assert board.a.champion_fitness == core.champion_fitness
        assert board.a.reevaluations == core.reevaluations
    board.finish()
    core.finish()
    got = [(e[0], e[1], e[2], ENDS[e[3]], e[4]) for e in board.a.hall]
    want = [
        (e.score, e.evaluations, e.adopted_at, e.ended_by, list(e.genome))
        for e in core.hall_of_fame
    ]
    assert got == want
