"""A store answers a repeated validation or hall-of-fame-ids read from memory while the
database is unchanged, and reads again once this or another connection changed it."""

import sqlite3

import pytest
from test_runs import SMALL

from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.store import Store


@pytest.fixture
def store(tmp_path):
    with new_experiment(tmp_path / "x", validate(SMALL)) as made:
        execute(made)
    with Store(tmp_path / "x") as opened:
        yield opened


def validated(store, values):
    ids = store.hall_of_fame_ids("online")
    store.replace_validation(
        [(e, "p", v) for e, v in zip(ids, values, strict=False)], {"covers": "top"}
    )
    return ids


def queries(store):
    """The SQL statements the store's connection runs from now on."""
    seen = []
    store.db.set_trace_callback(seen.append)
    return seen


def test_a_repeated_read_of_an_unchanged_database_runs_no_query(store):
    ids = validated(store, [3.0, 1.0, 2.0])
    first = store.validation("online")
    assert first == [(ids[0], 3.0), (ids[2], 2.0), (ids[1], 1.0)]
    first.append("changed by the caller")
    assert store.hall_of_fame_ids("online") == ids  # read (the validation changed the database)
    seen = queries(store)
    assert store.validation("online") == first[:3]
    assert store.hall_of_fame_ids("online") == ids
    assert store.hall_of_fame_ids("online") == ids
    assert [q for q in seen if "data_version" not in q] == []


def test_a_change_through_this_store_is_read(store):
    ids = validated(store, [3.0, 1.0])
    assert store.validation("online")[0] == (ids[0], 3.0)
    validated(store, [0.5, 4.0])
    assert store.validation("online") == [(ids[1], 4.0), (ids[0], 0.5)]


def test_a_commit_of_another_connection_is_read(store):
    ids = validated(store, [3.0, 1.0])
    assert len(store.validation("online")) == 2
    assert len(store.hall_of_fame_ids("online", top=1)) == 1
    other = sqlite3.connect(store.path)
    with other:
        other.execute("UPDATE validation SET fitness = 9.0 WHERE entry_id = ?", (ids[1],))
        other.execute("DELETE FROM hall_of_fame WHERE entry_id = ?", (ids[0],))
    other.close()
    assert store.validation("online") == [(ids[1], 9.0)]
    assert store.hall_of_fame_ids("online", top=1) == [ids[1]]
