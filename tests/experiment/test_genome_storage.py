"""Genomes are stored as their float64 bytes (schema version 2); a version-1 database, whose
genomes are JSON text, reads and exports the same, and a newer schema is refused."""

import json
import sqlite3
import struct

import pytest
from test_runs import SMALL

from embevo.errors import EmbevoError
from embevo.experiment.config import validate
from embevo.experiment.export import export
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.schema import SCHEMA_VERSION, decode_genome, encode_genome
from embevo.experiment.store import Store


def test_a_genome_of_floats_is_its_float64_bytes_and_reads_back_exactly():
    genome = [0.1, -1e-310, 2.0**0.5, -0.0, 4.0, 1.7976931348623157e308]
    stored = encode_genome(genome)
    assert stored == struct.pack("<6d", *genome)
    back = decode_genome(stored)
    assert [x.hex() for x in back] == [x.hex() for x in genome]  # bit for bit, -0.0 too
    assert decode_genome(json.dumps(genome)) == genome  # a version-1 genome


def test_integer_genes_stay_json_text():
    stored = encode_genome([1, 2.5, 3])
    assert stored == "[1, 2.5, 3]"
    assert decode_genome(stored) == [1, 2.5, 3]


@pytest.mark.parametrize("bad", [b"\x00" * 7, "{}", "[1,"])
def test_a_damaged_genome_is_a_value_error(bad):
    with pytest.raises(ValueError):
        decode_genome(bad)


@pytest.fixture
def finished(tmp_path):
    """A small finished experiment of this version."""
    with new_experiment(tmp_path / "x", validate(SMALL)) as store:
        execute(store)
    return tmp_path / "x"


def _as_version_1(folder):
    """Rewrite a database as version 1 wrote it: genomes as JSON text, no schema_version."""
    db = sqlite3.connect(folder / "results.sqlite")
    with db:
        rows = db.execute("SELECT entry_id, genome FROM hall_of_fame").fetchall()
        assert rows and all(isinstance(g, bytes) for _, g in rows)
        db.executemany(
            "UPDATE hall_of_fame SET genome = ? WHERE entry_id = ?",
            [(json.dumps(decode_genome(g)), e) for e, g in rows],
        )
        db.execute("DELETE FROM meta WHERE key = 'schema_version'")
    db.close()


def test_a_version_1_database_reads_and_exports_the_same(finished, tmp_path):
    with Store(finished) as store:
        assert store.get_meta("schema_version") == SCHEMA_VERSION
        hall = {label: store.hall_of_fame(label) for label in SMALL["algorithms"]}
        export(store, tmp_path / "new", "csv")
    _as_version_1(finished)
    with Store(finished) as store:
        assert {label: store.hall_of_fame(label) for label in SMALL["algorithms"]} == hall
        export(store, tmp_path / "old", "csv")
    for name in ("runs", "slots", "hall_of_fame", "validation", "lineage"):
        new = (tmp_path / "new" / f"{name}.csv").read_text()
        assert (tmp_path / "old" / f"{name}.csv").read_text() == new
    genome = next(iter(hall.values()))[0]["genome"]
    assert json.dumps(genome) in (tmp_path / "new" / "hall_of_fame.csv").read_text()


def test_a_newer_schema_is_refused_naming_the_file(finished):
    db = sqlite3.connect(finished / "results.sqlite")
    with db:
        db.execute("UPDATE meta SET value = '3' WHERE key = 'schema_version'")
    db.close()
    with pytest.raises(EmbevoError, match=r"results\.sqlite: its schema_version is '3'.*upgrade"):
        Store(finished)


def test_a_damaged_stored_genome_names_the_file_and_entry(finished):
    db = sqlite3.connect(finished / "results.sqlite")
    with db:
        db.execute("UPDATE hall_of_fame SET genome = x'00' WHERE entry_id = 1")
    db.close()
    with Store(finished) as store, pytest.raises(EmbevoError, match=r"sqlite: .*entry 1 .*bytes"):
        store.hall_of_fame("online")


def test_opening_a_whole_database_writes_nothing_and_an_older_one_gains_its_tables(
    finished, monkeypatch
):
    with Store(finished):
        pass
    seen = []
    real = sqlite3.connect

    def traced(*args, **kwargs):
        db = real(*args, **kwargs)
        db.set_trace_callback(seen.append)
        return db

    monkeypatch.setattr(sqlite3, "connect", traced)
    with Store(finished):
        pass
    monkeypatch.undo()
    assert not [q for q in seen if q.startswith(("CREATE", "INSERT", "BEGIN"))]
    db = sqlite3.connect(finished / "results.sqlite")
    with db:
        db.execute("DROP TABLE lineage")  # as a database from before swarms
    db.close()
    with Store(finished) as store:
        assert store.lineage_rows(1) == []
