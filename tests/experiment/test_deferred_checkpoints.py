"""A chunk result whose state is its own (the compiled twin's runs) has its checkpoint
written at the commit, the run's last one only: what another process sees is still, at
every commit, each run's checkpoint with exactly its slot rows."""

import contextlib
import json
import sqlite3

import pytest
from test_runs import SMALL

from embevo.experiment import store as store_module
from embevo.experiment.chunks import ChunkResult
from embevo.experiment.config import validate
from embevo.experiment.runner import new_experiment


def chunk(run_id, start, end, *, own=True):
    rows = [(run_id, s, "challenger", 1.0, "rejected", 2.0, 0.5, 0) for s in range(start, end)]
    state = {"algorithm": {"slots": end}}
    return ChunkResult(run_id, rows, end, state, [float(end), 0.0, 0.0], [], own_state=own)


def seen(path):
    """Per run: (its slot rows, its checkpoint's slot, the slots its state says), as
    another process sees them."""
    db = sqlite3.connect(path)
    try:
        out = {}
        for run_id, slot, state in db.execute("SELECT run_id, slot, state FROM checkpoints"):
            rows = db.execute("SELECT COUNT(*) FROM slots WHERE run_id = ?", (run_id,))
            out[run_id] = (rows.fetchone()[0], slot, json.loads(state)["algorithm"].get("slots"))
        return out
    finally:
        db.close()


@pytest.fixture
def store(tmp_path, monkeypatch):
    monkeypatch.setattr(store_module, "COMMIT_ROWS", 10)
    monkeypatch.setattr(store_module, "COMMIT_EVERY", 3600.0)
    store = new_experiment(tmp_path / "x", validate(SMALL))
    yield store
    with contextlib.suppress(sqlite3.ProgrammingError):  # closed by the test already
        store.close()


def test_a_commit_writes_each_runs_last_checkpoint(store):
    start = seen(store.path)
    assert store.save_progress([chunk(1, 0, 3), chunk(2, 0, 3)]) == 0  # nothing encoded yet
    assert seen(store.path) == start
    written = store.save_progress([chunk(1, 3, 6), chunk(2, 3, 6)])  # 12 rows: a commit
    assert written > 0
    now = seen(store.path)
    assert now[1] == now[2] == (6, 6, 6)
    assert now[3] == start[3]  # a run with no chunk keeps its checkpoint


def test_a_reader_in_the_writer_sees_the_unwritten_checkpoint(store):
    store.save_progress([chunk(1, 0, 4)])
    slot, state, pose = store.checkpoint(1)
    assert (slot, state, pose) == (4, {"algorithm": {"slots": 4}}, [4.0, 0.0, 0.0])


def test_a_failed_save_drops_the_unwritten_checkpoints(store):
    store.save_progress([chunk(1, 0, 6), chunk(2, 0, 6)])  # committed
    store.save_progress([chunk(1, 6, 8)])  # not yet
    with pytest.raises(sqlite3.Error):
        store.save_progress([chunk(2, 6, 8), ChunkResult(2, [(1,)], 9, {}, [], [])])
    store.save_progress([chunk(2, 6, 16)])  # a commit: run 1's slots 6..7 went with the failure
    assert seen(store.path)[1] == (6, 6, 6)
    assert seen(store.path)[2] == (16, 16, 16)


def test_close_and_a_state_that_is_not_its_own(store):
    store.save_progress([chunk(1, 0, 2)])
    store.save_progress([chunk(2, 0, 2, own=False)])  # encoded at once (still uncommitted)
    store.save_progress([chunk(1, 2, 4), chunk(2, 2, 3, own=False)])
    store.close()
    now = seen(store.path)
    assert now[1] == (4, 4, 4) and now[2] == (3, 3, 3)
