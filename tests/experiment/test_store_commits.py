"""A run's chunks are committed together (every COMMIT_ROWS slot rows or COMMIT_EVERY
seconds), a run's end and close() at once; a failed save leaves the last commit."""

import sqlite3

import pytest
from test_runs import SMALL

from embevo.experiment import store as store_module
from embevo.experiment.chunks import ChunkResult
from embevo.experiment.config import validate
from embevo.experiment.runner import new_experiment


def chunk(run_id, start, end, finished=False):
    rows = [(run_id, s, "challenger", 1.0, "rejected", 2.0, 0.5, 0) for s in range(start, end)]
    return ChunkResult(run_id, rows, end, {"algorithm": None}, [0.0, 0.0, 0.0], [], finished)


def seen(path):
    """(slot rows, checkpointed slot of run 1) as another process sees them."""
    db = sqlite3.connect(path)
    try:
        rows = db.execute("SELECT COUNT(*) FROM slots").fetchone()[0]
        slot = db.execute("SELECT MAX(slot) FROM checkpoints WHERE run_id = 1").fetchone()[0]
        return rows, slot
    finally:
        db.close()


def test_chunks_are_committed_together(tmp_path, monkeypatch):
    monkeypatch.setattr(store_module, "COMMIT_ROWS", 10)
    monkeypatch.setattr(store_module, "COMMIT_EVERY", 3600.0)
    store = new_experiment(tmp_path / "x", validate(SMALL))
    store.save_progress([chunk(1, 0, 4)])
    store.save_progress([chunk(1, 4, 8)])
    assert seen(store.path) == (0, 0)  # 8 rows: not yet (the checkpoint of its start)
    store.save_progress([chunk(1, 8, 12)])
    assert seen(store.path) == (12, 12)
    store.save_progress([chunk(1, 12, 14)])
    with pytest.raises(sqlite3.Error):  # a bad row: this save and the uncommitted one go
        store.save_progress([chunk(1, 14, 16), ChunkResult(1, [(1,)], 17, {}, [], [])])
    assert seen(store.path) == (12, 12)
    assert store.db.execute("SELECT COUNT(*) FROM slots").fetchone()[0] == 12
    store.save_progress([chunk(1, 12, 14)])
    store.save_progress([chunk(2, 0, 3, finished=True)])  # a run's end: at once
    assert seen(store.path) == (17, 14)
    store.save_progress([chunk(1, 14, 15)])
    store.close()  # what was saved is committed
    assert seen(store.path) == (18, 15)


def test_a_late_chunk_is_committed(tmp_path, monkeypatch):
    monkeypatch.setattr(store_module, "COMMIT_EVERY", 0.0)
    with new_experiment(tmp_path / "x", validate(SMALL)) as store:
        store.save_progress([chunk(1, 0, 2)])
        assert seen(store.path) == (2, 2)
