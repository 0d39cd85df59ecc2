"""The micro:bit board's algorithm is embevo.core's: on the same scripted fitnesses (a
fitness that depends only on the slot) both take the same decisions slot by slot and hold
the same genomes. Under CPython the board's floats are doubles, so they agree exactly."""

import os
import struct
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
    """The board's algorithm (its resident modules ask.py and tell.py, and INIT's overlays
    seed.py, lists.py and make.py) driven in a namespace of its own, as main.py makes it,
    with the core's names."""

    def __init__(self, *, seed, restart_after, hall_of_fame_size, p_reevaluate):
        self.ns = ns = {}
        for name in ("names.py", "base.py", "ask.py", "tell.py"):
            self.run(name)
        restart = "-" if restart_after is None else restart_after
        ns.update(n_in=8, journaled=0, restart_after=restart_after)
        ns["hall_of_fame_size"] = hall_of_fame_size
        ns["head"] = f"mb3 8 2 r {seed:x} {hall_of_fame_size or '-'} 2 2 {restart}\n".encode()
        for name in ("seed.py", "lists.py", "make.py"):
            self.run(name)
        ns["p_reevaluate"] = p_reevaluate

    def run(self, name):
        with open(name) as f:
            exec(f.read(), self.ns)

    def ask(self):
        self.ns["ask"]()
        return list(self.ns["pending"])

    def tell(self, fitness):
        return EVENTS[self.ns["tell"](fitness)]

    def finish(self):
        self.ns["keep"]("n")

    def hall(self):
        """The hall of fame, each entry's genome read from its file."""
        entries = []
        for score, evaluations, adopted_at, ended_by, number in self.ns["hall"]:
            with open(f"hil_h{number}", "rb") as f:
                genome = list(struct.unpack("<18d", f.read()))
            entries.append((score, evaluations, adopted_at, ENDS[ended_by], genome))
        return entries


pytestmark = pytest.mark.usefixtures("frozen_heap")  # (the board's gc.collect() calls)

fitnesses = st.lists(st.floats(-10.0, 10.0), min_size=1, max_size=60)


@settings(max_examples=25, deadline=None)
@given(
    fits=fitnesses,
    seed=st.integers(0, 2**40),
    restart=st.booleans(),
    p_reevaluate=st.floats(0.0, 0.9),
    hall=st.sampled_from([None, 1, 3]),
)
def test_same_events_and_genomes_as_the_core(overlays, fits, seed, restart, p_reevaluate, hall):
    # (the board runs the core's reevaluation "overwrite" and bounds "bounce" only: the
    # link refuses the others)
    core = (
        RestartOnline(seed=seed, restart_after=2, hall_of_fame_size=hall, p_reevaluate=p_reevaluate)
        if restart
        else OnePlusOneOnline(seed=seed, hall_of_fame_size=hall, p_reevaluate=p_reevaluate)
    )
    board = BoardAlgorithm(
        seed=seed,
        restart_after=2 if restart else None,
        hall_of_fame_size=hall,
        p_reevaluate=p_reevaluate,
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
    got = board.hall()
    want = [
        (e.score, e.evaluations, e.adopted_at, e.ended_by, list(e.genome))
        for e in core.hall_of_fame
    ]
    assert got == want
