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
    """The board program's folder (readable), as the working folder and on sys.path."""
    folder = board_folder(tmp_path_factory.mktemp("board"), minified=False)
    old = os.getcwd()
    os.chdir(folder)
    sys.path.insert(0, str(folder))
    try:
        yield folder
    finally:
        sys.path.remove(str(folder))
        sys.modules.pop("microbit", None)
        os.chdir(old)


class BoardAlgorithm:
    """The board's algorithm driven through its own overlays in a namespace of its own
    (as main.py makes it), with the core's names."""

    def __init__(self, folder, *, seed, restart_after, hall_of_fame_size, params):
        self.ns = ns = {}
        for name in ("names.py", "m.py"):
            self.run(name)
        ns.update(n_in=8, n_out=2, seed=seed, restart_after=restart_after)
        ns["hall_of_fame_size"] = hall_of_fame_size
        self.run("make.py")
        ns["average"] = params["reevaluation"] == "average"
        ns["clip"] = params["bounds"] == "clip"
        ns["p_reevaluate"] = params["p_reevaluate"]

    def run(self, name):
        """The overlay `name`, then the ones it asks for (as the board's loop does)."""
        ns = self.ns
        with open(name) as f:
            exec(f.read(), ns)
        while ns.get("todo"):
            with open(ns["todo"].pop(0)) as f:
                exec(f.read(), ns)

    def ask(self):
        self.run("ask.py")
        return list(self.ns["pending"])

    def tell(self, fitness):
        self.ns["fit"] = fitness
        self.run("tell.py")
        return EVENTS[self.ns["event"]]

    def finish(self):
        ns = self.ns
        ns["why"], ns["ended"], ns["reign"] = "n", ns["reign"], None
        self.run("hall.py")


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
        assert KINDS[board.ns["kind"]] == core.candidate_kind
        assert board.tell(f) == core.tell(f), f"slot {slot}"
        assert board.ns["sigma"] == core.sigma
        assert board.ns["champion_fitness"] == core.champion_fitness
        assert board.ns["reevaluations"] == core.reevaluations
    board.finish()
    core.finish()
    got = [(e[0], e[1], e[2], ENDS[e[3]], e[4]) for e in board.ns["hall"]]
    want = [
        (e.score, e.evaluations, e.adopted_at, e.ended_by, list(e.genome))
        for e in core.hall_of_fame
    ]
    assert got == want
