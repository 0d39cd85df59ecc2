"""A new experiment's database is built without journal or syncs of its own (under a
temporary name, synced once complete, then renamed): what comes out is whole, in WAL once
opened, and a build that fails leaves nothing."""

import sqlite3

import pytest
from test_runs import SMALL

from embevo.experiment import schema
from embevo.experiment.config import validate
from embevo.experiment.runner import new_experiment
from embevo.experiment.store import Store


def test_the_built_database_is_whole_and_in_wal(tmp_path):
    new_experiment(tmp_path / "x", validate(SMALL)).close()
    assert sorted(p.name for p in (tmp_path / "x").iterdir() if "sqlite" in p.name) == [
        "results.sqlite"
    ]  # no journal of the build left beside it
    db = sqlite3.connect(tmp_path / "x" / "results.sqlite")
    try:
        assert db.execute("PRAGMA integrity_check").fetchone() == ("ok",)
        assert db.execute("PRAGMA journal_mode").fetchone() == ("wal",)
        assert db.execute("SELECT COUNT(*) FROM checkpoints").fetchone()[0] == len(
            Store(tmp_path / "x").runs()
        )
    finally:
        db.close()


def test_a_failed_build_leaves_nothing(tmp_path, monkeypatch):
    def failing(db, meta, plans):
        db.execute("INSERT INTO meta VALUES ('half', '1')")
        raise OSError("disk full")

    monkeypatch.setattr(schema, "register_runs", failing)
    with pytest.raises(OSError, match="disk full"):
        new_experiment(tmp_path / "x", validate(SMALL))
    assert not (tmp_path / "x").exists()
