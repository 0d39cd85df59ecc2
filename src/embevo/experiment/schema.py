"""The tables of an experiment's results database, and its creation with every run
registered (`embevo.experiment.store.Store` reads and writes it)."""

from __future__ import annotations

import json
import re
import sqlite3
import struct
from collections.abc import Iterable, Sequence
from typing import Any

DB_NAME = "results.sqlite"
# 2: a genome (`hall_of_fame`, `closed_reigns`) is stored as the little-endian float64 bytes
# of its genes (a BLOB), or as JSON text where a gene is not a float; version 1 (no
# `schema_version` in `meta`) stored JSON text only, and reads the same.
SCHEMA_VERSION = 2

SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    run_id INTEGER PRIMARY KEY, algorithm TEXT NOT NULL, run_index INTEGER NOT NULL,
    seed TEXT NOT NULL, start_x REAL, start_y REAL, start_heading REAL,
    slots_done INTEGER NOT NULL DEFAULT 0, finished INTEGER NOT NULL DEFAULT 0,
    swarm INTEGER, robot INTEGER,
    UNIQUE (algorithm, run_index));
CREATE TABLE IF NOT EXISTS checkpoints (
    run_id INTEGER PRIMARY KEY REFERENCES runs, slot INTEGER NOT NULL,
    state TEXT NOT NULL, pose TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS slots (
    run_id INTEGER NOT NULL REFERENCES runs, slot INTEGER NOT NULL, kind TEXT NOT NULL,
    fitness REAL NOT NULL, event TEXT NOT NULL, champion_fitness REAL, sigma REAL NOT NULL,
    reevaluations INTEGER NOT NULL, PRIMARY KEY (run_id, slot)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS hall_of_fame (
    entry_id INTEGER PRIMARY KEY, run_id INTEGER NOT NULL REFERENCES runs, score REAL NOT NULL,
    evaluations INTEGER NOT NULL, adopted_at INTEGER NOT NULL, ended_by TEXT NOT NULL,
    genome TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS closed_reigns (
    run_id INTEGER NOT NULL REFERENCES runs, score REAL NOT NULL, evaluations INTEGER NOT NULL,
    adopted_at INTEGER NOT NULL, ended_by TEXT NOT NULL, genome TEXT NOT NULL);
CREATE INDEX IF NOT EXISTS closed_reigns_run ON closed_reigns (run_id);
CREATE TABLE IF NOT EXISTS lineage (
    run_id INTEGER NOT NULL REFERENCES runs, slot INTEGER NOT NULL, origin INTEGER NOT NULL,
    PRIMARY KEY (run_id, slot)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS validation (
    entry_id INTEGER NOT NULL REFERENCES hall_of_fame, pose TEXT NOT NULL, fitness REAL NOT NULL,
    PRIMARY KEY (entry_id, pose)) WITHOUT ROWID;
"""
# A new database's `validation` is kept in its key's order (WITHOUT ROWID; an older one's
# is a rowid table with a separate key index, kept as it is: every query reads both the
# same): one B-tree written per row instead of two, and its reads by entry id scan the
# rows themselves instead of the index and then the table.

# The order rows are exported in: their natural key, so exports are byte-identical.
NATURAL_KEYS = {
    "meta": "key",
    "runs": "run_id",
    "checkpoints": "run_id",
    "slots": "run_id, slot",
    "hall_of_fame": "entry_id",
    "validation": "entry_id, pose",
    "lineage": "run_id, slot",
}

RUN_COLUMNS = (
    "run_id",
    "algorithm",
    "run_index",
    "seed",
    "slots_done",
    "finished",
    "swarm",
    "robot",
)

SlotRow = tuple[int, int, str, float, str, float | None, float, int]
# A closed hall-of-fame entry as the runner streams it: (score, evaluations, adopted_at,
# ended_by, genome as a list, or as `encode_genome` stores it).
ClosedEntry = tuple[float, int, int, str, list[float] | bytes]


_FLOAT = {float}


def encode_genome(genome: Sequence[Any] | bytes) -> bytes | str:
    """A genome as the database stores it: its genes' float64 bytes (exact, and some 40x
    cheaper to write than JSON's shortest round-trip text), or JSON text if a gene is not
    a float (an external algorithm's integer genes stay integers). Bytes are taken as
    already encoded (the compiled twin's closed reigns)."""
    if type(genome) is bytes:
        return genome
    if set(map(type, genome)) <= _FLOAT or all(isinstance(x, float) for x in genome):
        return struct.pack(f"<{len(genome)}d", *genome)
    return json.dumps(list(genome))


def decode_genome(value: bytes | str) -> list[Any]:
    """The genome `encode_genome` stored (or a version-1 database's JSON text); ValueError
    if it is neither."""
    if isinstance(value, bytes):
        if len(value) % 8:
            raise ValueError(f"a genome of {len(value)} bytes, not a whole number of float64s")
        return list(struct.unpack(f"<{len(value) // 8}d", value))
    genome = json.loads(value)
    if not isinstance(genome, list):
        raise ValueError(f"a genome that is not a JSON list: {value[:40]!r}")
    return genome


def genome_text(value: bytes | str) -> str:
    """A stored genome as the JSON text a version-1 database held for it (exports)."""
    return value if isinstance(value, str) else json.dumps(decode_genome(value))


# The tables and indexes SCHEMA makes.
SCHEMA_OBJECTS = frozenset(re.findall(r"CREATE (?:TABLE|INDEX) IF NOT EXISTS (\w+)", SCHEMA))


def create_schema(db: sqlite3.Connection, *, wal: bool, existing: Iterable[str] = ()) -> None:
    """The tables (those missing: an older database gains the new ones; none is made, and
    no transaction is written, when `existing`, the names already in the database, holds
    them all). A new database records its `schema_version` in `meta`; an older one has
    none (version 1).

    `wal=False` is a database being built under a temporary name (`creation`), which is
    synced once complete and only then renamed, and deleted if its start is killed: it
    writes no journal file and syncs nothing itself (the syncs of each transaction took
    about half the CPU and four fifths of the wall time of its making)."""
    if wal:
        db.execute("PRAGMA synchronous=NORMAL")
    else:
        db.execute("PRAGMA synchronous=OFF")
        db.execute("PRAGMA journal_mode=MEMORY")
    if set(existing) >= SCHEMA_OBJECTS:
        if wal:
            db.execute("PRAGMA journal_mode=WAL")
        return
    new = not db.execute("SELECT 1 FROM sqlite_master LIMIT 1").fetchone()
    if new:
        db.execute("PRAGMA auto_vacuum = INCREMENTAL")  # a new database: before any table
    if wal:
        db.execute("PRAGMA journal_mode=WAL")
    with db:
        db.executescript(SCHEMA)
        if new:
            db.execute("INSERT INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))


def register_runs(
    db: sqlite3.Connection, meta: dict[str, Any], plans: Iterable[dict[str, Any]]
) -> None:
    """The config and version (`meta`) and every planned run with its first checkpoint, in
    one transaction: an experiment is registered whole or not at all."""
    with db:
        for key, value in meta.items():
            db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, json.dumps(value)))
        for plan in plans:
            cur = db.execute(
                "INSERT INTO runs (algorithm, run_index, seed, start_x, start_y, start_heading,"
                " swarm, robot) VALUES (?,?,?,?,?,?,?,?)",
                (
                    plan["label"], plan["run_index"], str(plan["seed"]), *plan["start"],
                    plan["swarm"], plan["robot"],
                ),
            )  # fmt: skip
            db.execute(
                "INSERT INTO checkpoints VALUES (?,?,?,?)",
                (cur.lastrowid, 0, json.dumps(plan["state"]), json.dumps(list(plan["start"]))),
            )
