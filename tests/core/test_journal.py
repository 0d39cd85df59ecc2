"""The slot journal: replaying a run's fitnesses rebuilds its algorithm exactly; a journal
that is corrupted, of another run or too short is refused with the file and line named."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from embevo.core import journal
from embevo.core.online import OnePlusOneOnline, RestartOnline

HEADER = "2 8 2 restart n_genes=18 seed=7"


def rugged(genome):
    """A deterministic slot fitness with awkward bits (negative zero, tiny, huge, NaN-free)."""
    x = sum((i % 3 - 1) * g for i, g in enumerate(genome))
    return math.sin(x) * 10.0 ** (int(abs(x) * 7) % 9 - 4)


def journaled_run(path, cls, slots, **params):
    algo = cls(**params)
    journal.write(str(path), HEADER, None, 0)
    for _ in range(slots):
        fitness = rugged(algo.ask())
        algo.tell(fitness)
        journal.write(str(path), HEADER, fitness)
    return algo


@settings(max_examples=25, deadline=None)
@given(
    cls=st.sampled_from([OnePlusOneOnline, RestartOnline]),
    seed=st.integers(0, 2**40),
    slots=st.integers(0, 80),
    cut=st.integers(0, 80),
)
def test_replay_rebuilds_the_state_after_any_slot(tmp_path_factory, cls, seed, slots, cut):
    path = tmp_path_factory.mktemp("j") / "journal.txt"
    params = dict(seed=seed, p_reevaluate=0.4, hall_of_fame_size=3)
    original = journaled_run(path, cls, slots, **params)
    cut = min(cut, slots)
    rebuilt = cls(**params)
    assert journal.replay(str(path), HEADER, rebuilt, cut) == cut
    prefix = cls(**params)
    for _ in range(cut):
        prefix.tell(rugged(prefix.ask()))
    assert rebuilt.state_dict() == prefix.state_dict()
    # The journal now ends at the cut: going on from there journals the new slots only.
    assert journal.replay(str(path), HEADER, cls(**params)) == cut
    if cut == slots:
        assert rebuilt.state_dict() == original.state_dict()


def test_replay_all_and_the_temporary_file_of_an_interrupted_rename(tmp_path):
    path = tmp_path / "journal.txt"
    original = journaled_run(path, RestartOnline, 30, seed=3)
    path.rename(str(path) + ".tmp")  # as if the board stopped between remove and rename
    rebuilt = RestartOnline(seed=3)
    assert journal.replay(str(path), HEADER, rebuilt) == 30
    assert rebuilt.state_dict() == original.state_dict()
    journal.remove(str(path))
    assert not path.exists() and not (tmp_path / "journal.txt.tmp").exists()


def test_bad_journals_are_refused_with_the_file_and_line(tmp_path):
    path = tmp_path / "journal.txt"
    journaled_run(path, RestartOnline, 5, seed=3)
    name = str(path)
    with pytest.raises(ValueError, match="is of another run"):
        journal.replay(name, "2 8 2 online seed=3", RestartOnline(seed=3), 2)
    with pytest.raises(ValueError, match="holds 5 slots, not 6"):
        journal.replay(name, HEADER, RestartOnline(seed=3), 6)
    lines = path.read_text().splitlines(keepends=True)
    lines[3] = lines[3].replace("0", "1", 1) if "0" in lines[3] else lines[3].replace("1", "0", 1)
    path.write_text("".join(lines))
    with pytest.raises(ValueError, match=f"journal {name} line 4 is corrupted"):
        journal.replay(name, HEADER, RestartOnline(seed=3), 5)
    journal.replay(name, HEADER, RestartOnline(seed=3), 2)  # the lines before it still serve
    with pytest.raises(ValueError, match="no journal"):
        journal.replay(str(tmp_path / "missing.txt"), HEADER, RestartOnline(seed=3), 1)
