"""The slot journal: replaying a run's fitnesses rebuilds its algorithm exactly; a journal
that is corrupted, of another run or too short is refused with the file and line named;
it is append-only (a constant number of bytes per slot), a torn last line is dropped by its
CRC, and a replay reads each line once."""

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
    journal.start(str(path), HEADER)
    for _ in range(slots):
        fitness = rugged(algo.ask())
        algo.tell(fitness)
        journal.append(str(path), fitness)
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


PARAMS = {"n_genes": 18, "seed": 7, "hall_of_fame_size": 4, "restart_after": 3}
TEST_HEADER = "test restart seed=7"


def fitnesses(n):
    return [((k * 37) % 11) / 3.0 for k in range(n)]


class Counting:
    """`open` for the journal module that counts the bytes written and the lines read."""

    def __init__(self):
        self.written = 0
        self.lines_read = 0

    def __call__(self, path, mode="r"):
        counter = self
        real = open(path, mode)  # noqa: SIM115 (closed by the journal, as the real file)

        class File:
            def write(self, text):
                counter.written += len(text)
                return real.write(text)

            def readline(self):
                counter.lines_read += 1
                return real.readline()

            def close(self):
                real.close()

        return File()


def journal_of(path, n):
    journal.start(str(path), TEST_HEADER)
    for f in fitnesses(n):
        journal.append(str(path), f)


def told(n):
    algorithm = RestartOnline(**PARAMS)
    for f in fitnesses(n):
        algorithm.ask()
        algorithm.tell(f)
    return algorithm


def replayed(path, slots=None):
    algorithm = RestartOnline(**PARAMS)
    k = journal.replay(str(path), TEST_HEADER, algorithm, slots)
    return k, algorithm


def test_bytes_written_per_slot_do_not_grow_with_the_slot_index(tmp_path, monkeypatch):
    path = tmp_path / "j.txt"
    counting = Counting()
    monkeypatch.setattr(journal, "open", counting, raising=False)
    journal.start(str(path), TEST_HEADER)
    per_slot = {}
    for slot, f in enumerate(fitnesses(3000)):
        before = counting.written
        journal.append(str(path), f)
        per_slot[slot] = counting.written - before
    assert per_slot[0] == per_slot[10] == per_slot[2999] == 26
    assert set(per_slot.values()) == {26}
    assert path.stat().st_size == len(TEST_HEADER) + 10 + 26 * 3000


@pytest.mark.parametrize("n", [500, 2000])
def test_replay_reads_each_line_once(tmp_path, monkeypatch, n):
    path = tmp_path / "j.txt"
    journal_of(path, n)
    counting = Counting()
    monkeypatch.setattr(journal, "open", counting, raising=False)
    k, algorithm = replayed(path)
    assert k == n
    assert counting.lines_read == n + 2  # the header, n slots, the end of the file
    assert counting.written == 0  # nothing to drop: nothing rewritten
    assert algorithm.state_dict() == told(n).state_dict()


@pytest.mark.parametrize("cut", [1, 5, 17, 25])
def test_a_torn_last_line_is_dropped_and_the_resume_is_exact(tmp_path, cut):
    path = tmp_path / "j.txt"
    journal_of(path, 40)
    data = path.read_bytes()
    path.write_bytes(data[:-cut])  # a reset in the middle of the 40th append
    k, algorithm = replayed(path)
    assert k == 39
    assert algorithm.state_dict() == told(39).state_dict()
    # The torn line is gone from the file: the run goes on appending after slot 39.
    assert path.read_bytes() == data[:-26]
    journal.append(str(path), fitnesses(40)[39])
    assert replayed(path)[1].state_dict() == told(40).state_dict()


def test_a_torn_line_is_not_a_slot_the_host_logged(tmp_path):
    path = tmp_path / "j.txt"
    journal_of(path, 10)
    path.write_bytes(path.read_bytes()[:-3])
    with pytest.raises(ValueError, match="holds 9 slots, not 10"):
        replayed(path, 10)


def test_a_corrupted_line_before_the_last_is_an_error(tmp_path):
    path = tmp_path / "j.txt"
    journal_of(path, 10)
    lines = path.read_text().splitlines(keepends=True)
    lines[4] = lines[4].replace("0", "1", 1) if "0" in lines[4] else lines[4].replace("f", "e", 1)
    path.write_text("".join(lines))
    with pytest.raises(ValueError, match="line 5 is corrupted"):
        replayed(path)


def test_slots_the_host_never_logged_are_dropped(tmp_path):
    path = tmp_path / "j.txt"
    journal_of(path, 12)
    k, algorithm = replayed(path, 7)
    assert k == 7 and algorithm.state_dict() == told(7).state_dict()
    assert len(path.read_text().splitlines()) == 1 + 7
    assert not (tmp_path / "j.txt.tmp").exists()


def test_another_runs_journal_is_refused(tmp_path):
    path = tmp_path / "j.txt"
    journal.start(str(path), "another run")
    with pytest.raises(ValueError, match="is of another run"):
        replayed(path)


def test_an_interrupted_rename_is_finished(tmp_path):
    # A filesystem whose rename does not replace: `start` removed the old journal and
    # stopped before renaming the new one.
    path = tmp_path / "j.txt"
    journal_of(path, 5)
    path.rename(tmp_path / "j.txt.tmp")
    k, _ = replayed(path)
    assert k == 5 and path.exists() and not (tmp_path / "j.txt.tmp").exists()
