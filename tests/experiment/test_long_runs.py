"""Long runs: the work of a chunk does not grow with the run; exports are byte-identical."""

import json
from pathlib import Path

import pytest
from test_runs import SMALL, results

from embevo.cli.main import main
from embevo.core.medea import MEDEA
from embevo.core.online import OnePlusOneOnline
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.store import Store


def measure(folder: Path, slots: int, monkeypatch, **changes) -> tuple[int, list[int]]:
    """(algorithm rebuilds from a state, bytes of a run's live state per chunk, as its
    checkpoint holds it: the store writes the last one of each run at a commit) of one run."""
    rebuilds = []
    state_bytes = []
    original = OnePlusOneOnline.__dict__["from_state_dict"].__func__

    def counting(cls, state):
        rebuilds.append(1)
        return original(cls, state)

    save = Store.save_progress

    def recording(self, chunks):
        chunks = list(chunks)
        if chunks:
            sizes = [len(json.dumps(c.state)) + len(json.dumps(c.pose)) for c in chunks]
            state_bytes.append(sum(sizes) / len(chunks))
        return save(self, chunks)

    monkeypatch.setattr(OnePlusOneOnline, "from_state_dict", classmethod(counting))
    monkeypatch.setattr(Store, "save_progress", recording)
    config = validate({**SMALL, "slots": slots, "checkpoint_every": 5, **changes})
    with new_experiment(folder, config) as store:
        execute(store)
    monkeypatch.undo()
    return len(rebuilds), state_bytes


@pytest.mark.parametrize(
    ("changes", "robot_runs", "batches"),
    [({}, 4, 1), ({"arena": "field", "robots": 3, "runs": 1}, 6, 2)],  # 2 swarms of 3
)
def test_the_work_of_a_chunk_does_not_grow_with_the_run(
    tmp_path, monkeypatch, changes, robot_runs, batches
):
    short_rebuilds, short_bytes = measure(tmp_path / "short", 20, monkeypatch, **changes)
    long_rebuilds, long_bytes = measure(tmp_path / "long", 400, monkeypatch, **changes)
    # the algorithms are rebuilt from the database when the run starts (and its checkpoint
    # checked once), never per chunk
    assert short_rebuilds == long_rebuilds <= 2 * robot_runs
    assert len(long_bytes) == batches * 400 // 5  # one transaction per batch and chunk
    # a checkpoint is the small live state: closed hall-of-fame entries are not in it
    assert max(long_bytes) <= 1.1 * max(short_bytes)
    with Store(tmp_path / "long") as store:
        assert len(store.hall_of_fame("restart")) > 20


def test_a_bounded_hall_of_fame_keeps_the_same_entries_drained_or_not(tmp_path):
    """Drained to the database every chunk or kept in memory for the whole run (a single
    chunk), a hall of fame bounded to K ends with the same K entries."""

    def run(name, every):
        config = validate(
            {
                **SMALL,
                "slots": 60,
                "checkpoint_every": every,
                "algorithms": {
                    "online": {"type": "online", "hall_of_fame_size": 3},
                    "restart": {"type": "restart", "restart_after": 2, "hall_of_fame_size": 2},
                },
            }
        )
        with new_experiment(tmp_path / name, config) as store:
            execute(store)
        return results(tmp_path / name)

    drained, whole = run("drained", 1), run("whole", 60)
    assert drained == whole
    assert len(drained["hall"]) == 2 * 3 + 2 * 2


def test_exports_are_byte_identical_whatever_the_jobs(tmp_path):
    exported = []
    for jobs in (1, 2):
        folder = tmp_path / f"jobs{jobs}"
        with new_experiment(folder, validate(SMALL)) as store:
            execute(store, jobs=jobs)
        assert main(["validate", str(folder), "--quiet"]) == 0
        assert main(["export", str(folder), "--format", "csv"]) == 0
        exported.append({p.name: p.read_bytes() for p in sorted((folder / "export").glob("*.csv"))})
    assert exported[0] == exported[1]
    assert set(exported[0]) == {
        f"{t}.csv" for t in ("runs", "slots", "hall_of_fame", "validation", "lineage")
    }
    assert exported[0]["validation.csv"].count(b"\n") > 1


@pytest.mark.parametrize("jobs", [1, 2])
def test_medea_swarms_keep_their_hall_of_fame_in_the_database(tmp_path, jobs, monkeypatch):
    """mEDEA closes an entry every slot: they leave the live algorithm every chunk."""
    sizes = []
    original = MEDEA.state_dict

    def recording(self):
        sizes.append(len(self._hall))
        return original(self)

    monkeypatch.setattr(MEDEA, "state_dict", recording)
    config = validate(
        {
            **SMALL,
            "arena": "field",
            "robots": 3,
            "radio_range": 50.0,
            "runs": 1,
            "slots": 30,
            "algorithms": {"medea": {"type": "medea"}},
        }
    )
    with new_experiment(tmp_path / "m", config) as store:
        execute(store, jobs=jobs)
        assert len(store.hall_of_fame("medea")) > 3 * 5
    if jobs == 1:
        assert sizes and max(sizes) == 0


@pytest.mark.parametrize("robots", [1, 3])
def test_slots_run_in_pieces_give_the_results_of_whole_slots(tmp_path, monkeypatch, robots):
    """A long slot runs in compiled pieces (so that Ctrl-C is seen between them): the
    results are bit-identical to whole slots, alone or in a swarm sharing an arena."""
    from embevo.experiment import stepping
    from embevo.sim import BatchWorld

    changes = {"arena": "field", "robots": robots, "runs": 1} if robots > 1 else {}
    config = validate({**SMALL, **changes})
    with new_experiment(tmp_path / "whole", config) as store:
        execute(store)
    pieces = []
    original = BatchWorld.run_slot_part

    def counting(self, genomes, recovery_steps, start, stop, fitness, trajectory=False):
        pieces.append(stop - start)
        return original(self, genomes, recovery_steps, start, stop, fitness, trajectory)

    monkeypatch.setattr(BatchWorld, "run_slot_part", counting)
    monkeypatch.setattr(stepping, "PIECE_STEPS", 13)  # 10 steps a slot in pieces of 2 to 4
    with new_experiment(tmp_path / "pieces", config) as store:
        execute(store)
    assert pieces and max(pieces) < 10
    assert results(tmp_path / "pieces") == results(tmp_path / "whole")
