"""The results database of one experiment: SQLite (stdlib), WAL, written in transactions.

Everything a run produces goes here as it is produced: the config, every slot of every
run, a checkpoint per run every `checkpoint_every` slots, the hall-of-fame entries with
their genomes when a run ends, and the validation results. A process killed at any
moment leaves a readable database holding every completed transaction.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from embevo.errors import EmbevoError

DB_NAME = "results.sqlite"
SCHEMA_VERSION = 1

_SCHEMA = """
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
    reevaluations INTEGER NOT NULL, PRIMARY KEY (run_id, slot));
CREATE TABLE IF NOT EXISTS hall_of_fame (
    entry_id INTEGER PRIMARY KEY, run_id INTEGER NOT NULL REFERENCES runs, score REAL NOT NULL,
    evaluations INTEGER NOT NULL, adopted_at INTEGER NOT NULL, ended_by TEXT NOT NULL,
    genome TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS lineage (
    run_id INTEGER NOT NULL REFERENCES runs, slot INTEGER NOT NULL, origin INTEGER NOT NULL,
    PRIMARY KEY (run_id, slot));
CREATE TABLE IF NOT EXISTS validation (
    entry_id INTEGER NOT NULL REFERENCES hall_of_fame, pose TEXT NOT NULL, fitness REAL NOT NULL,
    PRIMARY KEY (entry_id, pose));
"""

SlotRow = tuple[int, int, str, float, str, float | None, float, int]


class Store:
    """An experiment's database; use as a context manager or call `close()`."""

    def __init__(self, folder: str | Path, *, create: bool = False) -> None:
        self.folder = Path(folder)
        self.path = self.folder / DB_NAME
        if not create and not self.path.exists():
            raise EmbevoError(
                f"{self.folder}: no experiment here (expected {DB_NAME}; run `embevo run` first)"
            )
        self.folder.mkdir(parents=True, exist_ok=True)
        try:
            self.db = sqlite3.connect(self.path, timeout=60.0)
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=NORMAL")
            with self.db:
                self.db.executescript(_SCHEMA)
        except sqlite3.DatabaseError as error:
            raise EmbevoError(f"{self.path}: not a readable embevo database ({error})") from None

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self.db.close()

    # -- meta ---------------------------------------------------------------------

    def set_meta(self, key: str, value: Any) -> None:
        with self.db:
            self.db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, json.dumps(value)))

    def get_meta(self, key: str, default: Any = None) -> Any:
        row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return default if row is None else json.loads(row[0])

    def config(self) -> Any:
        """The experiment's validated config (an `ExperimentConfig`)."""
        from embevo.experiment.config import validate

        raw = self.get_meta("config")
        if not isinstance(raw, dict):
            raise EmbevoError(
                f"{self.path}: holds no experiment config (not made by `embevo run`?)"
            )
        return validate(raw, where=f"{self.path} (its config)")

    # -- runs and checkpoints -----------------------------------------------------

    def add_run(
        self,
        algorithm: str,
        run_index: int,
        seed: int,
        start: tuple[float, float, float],
        *,
        swarm: int | None = None,
        robot: int | None = None,
    ) -> int:
        """Register a run (robot `robot` of swarm `swarm` when several robots share an arena)."""
        with self.db:
            cur = self.db.execute(
                "INSERT INTO runs (algorithm, run_index, seed, start_x, start_y, start_heading, swarm, robot)"
                " VALUES (?,?,?,?,?,?,?,?)",
                (algorithm, run_index, str(seed), *start, swarm, robot),
            )
        return int(cur.lastrowid)

    def runs(self) -> list[dict[str, Any]]:
        cur = self.db.execute("SELECT * FROM runs ORDER BY run_id")
        names = [d[0] for d in cur.description]
        return [dict(zip(names, row, strict=True)) for row in cur.fetchall()]

    def checkpoint(self, run_id: int) -> tuple[int, dict[str, Any], list[float]] | None:
        row = self.db.execute(
            "SELECT slot, state, pose FROM checkpoints WHERE run_id = ?", (run_id,)
        ).fetchone()
        return None if row is None else (row[0], json.loads(row[1]), json.loads(row[2]))

    def save_chunk(
        self,
        run_id: int,
        slot_rows: Iterable[SlotRow],
        slot: int,
        state: dict[str, Any],
        pose: list[float],
        hall_of_fame: list[dict[str, Any]] | None,
        lineage_rows: Iterable[tuple[int, int, int]] = (),
    ) -> None:
        """One transaction: the chunk's slots, the run's new checkpoint, and its hall of fame if it ended."""
        self.save_chunks([(run_id, slot_rows, slot, state, pose, hall_of_fame, lineage_rows)])

    def save_chunks(self, chunks: Iterable[tuple]) -> None:
        """Several `save_chunk` argument tuples in one transaction (a swarm's robots together)."""
        with self.db:
            for args in chunks:
                self._write_chunk(*args)

    def _write_chunk(
        self,
        run_id: int,
        slot_rows: Iterable[SlotRow],
        slot: int,
        state: dict[str, Any],
        pose: list[float],
        hall_of_fame: list[dict[str, Any]] | None,
        lineage_rows: Iterable[tuple[int, int, int]] = (),
    ) -> None:
        db = self.db
        db.executemany("INSERT OR REPLACE INTO slots VALUES (?,?,?,?,?,?,?,?)", slot_rows)
        db.executemany("INSERT OR REPLACE INTO lineage VALUES (?,?,?)", lineage_rows)
        db.execute(
            "INSERT OR REPLACE INTO checkpoints VALUES (?,?,?,?)",
            (run_id, slot, json.dumps(state), json.dumps(pose)),
        )
        finished = hall_of_fame is not None
        if finished:
            db.execute("DELETE FROM hall_of_fame WHERE run_id = ?", (run_id,))
            db.executemany(
                "INSERT INTO hall_of_fame (run_id, score, evaluations, adopted_at, ended_by, genome) VALUES (?,?,?,?,?,?)",
                [
                    (
                        run_id,
                        e["score"],
                        e["evaluations"],
                        e["adopted_at"],
                        e["ended_by"],
                        json.dumps(e["genome"]),
                    )
                    for e in hall_of_fame
                ],
            )
        db.execute(
            "UPDATE runs SET slots_done = ?, finished = ? WHERE run_id = ?",
            (slot, int(finished), run_id),
        )

    # -- results ------------------------------------------------------------------

    def lineage_rows(self, run_id: int) -> list[tuple[int, int]]:
        """(slot, origin robot) of the genome each slot of a swarm robot ran."""
        return self.db.execute(
            "SELECT slot, origin FROM lineage WHERE run_id = ? ORDER BY slot", (run_id,)
        ).fetchall()

    def slot_rows(self, run_id: int) -> list[SlotRow]:
        return self.db.execute(
            "SELECT * FROM slots WHERE run_id = ? ORDER BY slot", (run_id,)
        ).fetchall()

    def hall_of_fame(self, algorithm: str) -> list[dict[str, Any]]:
        """The union of the hall of fame of every run of `algorithm`, best score first."""
        cur = self.db.execute(
            "SELECT h.entry_id, h.run_id, h.score, h.evaluations, h.adopted_at, h.ended_by, h.genome"
            " FROM hall_of_fame h JOIN runs r USING (run_id) WHERE r.algorithm = ?"
            " ORDER BY h.score DESC, h.run_id, h.adopted_at",
            (algorithm,),
        )
        keys = ("entry_id", "run_id", "score", "evaluations", "adopted_at", "ended_by", "genome")
        entries = [dict(zip(keys, row, strict=True)) for row in cur.fetchall()]
        for e in entries:
            e["genome"] = json.loads(e["genome"])
        return entries

    def save_validation(self, rows: list[tuple[int, str, float]]) -> None:
        with self.db:
            self.db.executemany("INSERT OR REPLACE INTO validation VALUES (?,?,?)", rows)

    def validation(self, algorithm: str) -> list[tuple[int, float]]:
        """(entry_id, mean validation fitness over the poses) for each validated entry of `algorithm`."""
        return self.db.execute(
            "SELECT v.entry_id, AVG(v.fitness) FROM validation v JOIN hall_of_fame h USING (entry_id)"
            " JOIN runs r USING (run_id) WHERE r.algorithm = ? GROUP BY v.entry_id ORDER BY AVG(v.fitness) DESC",
            (algorithm,),
        ).fetchall()

    def table(self, name: str) -> tuple[list[str], list[tuple[Any, ...]]]:
        """Column names and rows of a table, for export."""
        if name not in (
            "meta",
            "runs",
            "checkpoints",
            "slots",
            "hall_of_fame",
            "validation",
            "lineage",
        ):
            raise EmbevoError(f"unknown table {name!r}")
        cur = self.db.execute(f"SELECT * FROM {name}")
        return [d[0] for d in cur.description], cur.fetchall()
