"""The results database of one experiment: SQLite (stdlib), WAL, written in transactions.

Everything a run produces goes here as it is produced: the config, every slot of every
run, a checkpoint per run every `checkpoint_every` slots, the hall-of-fame entries with
their genomes when a run ends, and the validation results. A process killed at any
moment leaves a readable database holding every completed transaction (a run's chunks
are committed together, every 4096 slot rows or quarter of a second).
"""

from __future__ import annotations

import json
import os
import sqlite3
import time
from collections.abc import Iterable, Iterator
from itertools import chain
from operator import itemgetter
from pathlib import Path
from typing import Any

from embevo.errors import EmbevoError
from embevo.experiment.lock import FolderLock
from embevo.experiment.schema import (
    DB_NAME,
    NATURAL_KEYS,
    RUN_COLUMNS,
    SCHEMA_VERSION,
    SlotRow,
    create_schema,
    decode_genome,
    encode_genome,
    genome_text,
)

# The chunks of a run are committed together (`Store.save_progress`): once they hold this
# many slot rows, or this many seconds after the last commit. (A reproduce's chunk holds
# some 1300 rows of its 28 runs: at 1000 each chunk was its own commit, and rewrote every
# run's checkpoint.)
COMMIT_ROWS = 4096
COMMIT_EVERY = 0.25
# The most rows one INSERT statement of `Store.insert_rows` holds (a power of two).
STATEMENT_ROWS = 256


class Store:
    """An experiment's database; use as a context manager or call `close()`.

    `lock=True` (or a `FolderLock` already held) makes this the folder's one writer until
    `close()`; a second writer is refused with a clear message.
    """

    def __init__(
        self,
        folder: str | Path,
        *,
        create: bool = False,
        lock: bool | FolderLock = False,
        config: Any = None,
    ) -> None:
        self.folder = Path(folder)
        self.path = self.folder / DB_NAME
        self._lock: FolderLock | None = None
        self._config = config  # the checked config, once read (or the one it was made with)
        self._committed = time.monotonic()  # when chunks were last committed
        self._rows = 0  # slot rows saved since
        self._memo: dict[tuple[Any, ...], tuple[tuple[int, int], Any]] = {}  # `_remembered`
        self._statements: dict[tuple[str, int, int], str] = {}  # `insert_rows`
        # run id -> its last chunk result since the last commit whose checkpoint is written
        # at the commit (`save_progress`)
        self._unwritten: dict[int, Any] = {}
        if self.folder.exists() and not self.folder.is_dir():
            raise EmbevoError(f"{self.folder}: is a file, not an experiment folder")
        if self.path.is_symlink():
            raise EmbevoError(
                f"{self.path}: is a symbolic link (to {os.readlink(self.path)}); an experiment's"
                " database must be a file of its own folder"
            )
        if not create and not self.path.is_file():
            raise EmbevoError(
                f"{self.folder}: no experiment here (expected {DB_NAME}; run `embevo run` first)"
            )
        if not create and self.path.stat().st_size == 0:
            raise EmbevoError(f"{self.path}: not a readable embevo database (an empty file)")
        self.folder.mkdir(parents=True, exist_ok=True)
        if lock is True:
            self._lock = FolderLock(self.folder)
        elif isinstance(lock, FolderLock):
            self._lock = lock
        try:
            self.db = sqlite3.connect(self.path, timeout=60.0)
            tables = {r[0] for r in self.db.execute("SELECT name FROM sqlite_master")}
            # Another program's database is read, never changed: it just holds no experiment.
            self.foreign = bool(tables) and "meta" not in tables
            if not self.foreign:
                create_schema(self.db, wal=True, existing=tables)
                self._check_version()
        except sqlite3.DatabaseError as error:
            self.release_lock()
            raise EmbevoError(f"{self.path}: not a readable embevo database ({error})") from None

    def _check_version(self) -> None:
        """Refuse a database of a newer schema than this embevo reads (one line, what to do)."""
        row = self.db.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        text = "1" if row is None else str(row[0])
        if text.isdigit() and 1 <= int(text) <= SCHEMA_VERSION:
            return
        self.db.close()
        self.release_lock()
        raise EmbevoError(
            f"{self.path}: its schema_version is {text[:20]!r}, but this embevo reads versions"
            f" 1 to {SCHEMA_VERSION}: read it with the newer embevo that made it, or upgrade"
        )

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self.db.in_transaction or self._unwritten:  # whole chunks (a failed save rolled
            self.commit()  # its own back)
        self.db.close()
        self.release_lock()

    # -- the writer's lock ---------------------------------------------------------

    @property
    def locked(self) -> bool:
        return self._lock is not None and self._lock.held

    def lock(self) -> None:
        """Become the folder's one writer (a clear EmbevoError if another process is)."""
        if not self.locked:
            self._lock = FolderLock(self.folder)

    def release_lock(self) -> None:
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    # -- meta ---------------------------------------------------------------------

    def set_meta(self, key: str, value: Any) -> None:
        with self.db:
            self.db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, json.dumps(value)))

    def get_meta(self, key: str, default: Any = None) -> Any:
        if self.foreign:
            return default
        try:
            row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
            return default if row is None else json.loads(row[0])
        except (sqlite3.DatabaseError, json.JSONDecodeError, TypeError) as error:
            raise EmbevoError(
                f"{self.path}: its meta key {key!r} is not readable ({error})"
            ) from None

    def config(self) -> Any:
        """The experiment's validated config (an `ExperimentConfig`), checked once per store:
        the database's config is written when it is made and never changed."""
        if self._config is None:
            self._config = self._read_config()
        return self._config

    def _read_config(self) -> Any:
        from embevo.experiment.config import validate

        raw = self.get_meta("config")
        if not isinstance(raw, dict):
            raise EmbevoError(
                f"{self.path}: holds no experiment config (not made by `embevo run`?)"
            )
        # Reading results runs no code: a module the config names is imported only where a
        # command must run it (`embevo.plugins`).
        return validate(raw, where=f"{self.path} (its config)", load_code=False)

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
        missing = [c for c in RUN_COLUMNS if c not in names]
        if missing:
            raise EmbevoError(f"{self.path}: its runs table lacks the columns {missing}")
        return [dict(zip(names, row, strict=True)) for row in cur.fetchall()]

    def progress(self) -> tuple[int, int]:
        """(slots done, runs finished) over every run."""
        done, finished = self.db.execute(
            "SELECT COALESCE(SUM(slots_done), 0), COALESCE(SUM(finished), 0) FROM runs"
        ).fetchone()
        return int(done), int(finished)

    def checkpoint(self, run_id: int) -> tuple[int, dict[str, Any], list[float]] | None:
        self._write_checkpoints(self._take_unwritten())  # (uncommitted still)
        row = self.db.execute(
            "SELECT slot, state, pose FROM checkpoints WHERE run_id = ?", (run_id,)
        ).fetchone()
        if row is None:
            return None
        try:
            return row[0], json.loads(row[1]), json.loads(row[2])
        except (json.JSONDecodeError, TypeError) as error:
            raise EmbevoError(
                f"{self.path}: the checkpoint of run {run_id} is not readable ({error})"
            ) from None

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
                        encode_genome(e["genome"]),
                    )
                    for e in hall_of_fame
                ],
            )
        db.execute(
            "UPDATE runs SET slots_done = ?, finished = ? WHERE run_id = ?",
            (slot, int(finished), run_id),
        )

    # -- what a chunk of an `embevo run` changes --------------------------------------

    def insert_rows(self, head: str, width: int, rows: list[tuple[Any, ...]]) -> None:
        """`head` (``INSERT [OR REPLACE] INTO table``) of every row, in order, by statements
        of many rows each (``VALUES (?,?),(?,?),...``): one bound statement per row costs
        SQLite's statement reset and the module's call again, a quarter of a chunk's
        inserts. The statements hold a power of two of rows (up to `STATEMENT_ROWS`, and
        within SQLite's limit on parameters), so that a few stay prepared whatever the
        number of rows."""
        db = self.db
        most = STATEMENT_ROWS
        while most > 1 and most * width > db.getlimit(sqlite3.SQLITE_LIMIT_VARIABLE_NUMBER):
            most //= 2
        at, n = 0, len(rows)
        while at < n:
            size = min(most, 1 << ((n - at).bit_length() - 1))  # the largest that fits
            key = (head, width, size)
            sql = self._statements.get(key)
            if sql is None:
                row = "(" + ",".join("?" * width) + ")"
                sql = self._statements[key] = f"{head} VALUES " + ",".join([row] * size)
            db.execute(sql, list(chain.from_iterable(rows[at : at + size])))
            at += size

    def save_progress(self, chunks: Iterable[Any]) -> int:
        """Write chunk results (`runner.ChunkResult`): only what changed (the new slot and
        lineage rows, the hall-of-fame entries closed in the chunk, the small live state),
        never the history. When the last run ends, the hall of fame is made. Returns the
        bytes of state written (for tests).

        Whole calls are committed together, every `COMMIT_ROWS` slot rows or `COMMIT_EVERY`
        seconds (a chunk takes milliseconds, and its own transaction cost as much as its
        rows): a kill -9 leaves the database as it was after the last commit, every run at a
        checkpoint with its slots, and loses at most that much work. A run's end, the hall
        of fame and `close()` commit at once.

        A chunk result whose state is its own (`ChunkResult.own_state`: no live object
        shares it) has its checkpoint encoded and written only at the commit, and then only
        the run's last one: the ones in between would be replaced unread (some 30 us of
        JSON each)."""
        db = self.db
        state_bytes = 0
        chunks = list(chunks)
        try:  # each table's rows of every chunk in a few statements of many rows
            slot_rows = list(chain.from_iterable(c.slot_rows for c in chunks))
            self.insert_rows("INSERT OR REPLACE INTO slots", 8, slot_rows)
            self._rows += len(slot_rows)
            if any(c.lineage_rows for c in chunks):
                lineage = list(chain.from_iterable(c.lineage_rows for c in chunks))
                self.insert_rows("INSERT OR REPLACE INTO lineage", 3, lineage)
            closed = [
                (c.run_id, s, n, a, e, encode_genome(g))
                for c in chunks
                for s, n, a, e, g in c.closed
            ]
            self.insert_rows("INSERT INTO closed_reigns", 6, closed)
            now = []  # the checkpoints written in this call, the others at the commit
            for c in chunks:
                if c.own_state and not c.finished:
                    self._unwritten[c.run_id] = c
                else:
                    self._unwritten.pop(c.run_id, None)
                    now.append(c)
            ended = [c for c in chunks if c.finished]
            for c in ended:
                self._keep_best(c.run_id, c.hall_of_fame_size)
            db.executemany(
                "UPDATE runs SET slots_done = ?, finished = ? WHERE run_id = ?",
                [(c.slot, int(c.finished), c.run_id) for c in chunks],
            )
            finished = bool(ended)
            # Every run can have ended only if one ended here (or, with no chunks, before).
            made = False
            if finished or not chunks:
                unfinished = db.execute("SELECT 1 FROM runs WHERE finished = 0 LIMIT 1").fetchone()
                made = unfinished is None and self._make_hall_of_fame()
            late = time.monotonic() - self._committed >= COMMIT_EVERY
            due = finished or made or late or self._rows >= COMMIT_ROWS
            state_bytes = self._write_checkpoints(now + (self._take_unwritten() if due else []))
        except BaseException:
            db.rollback()  # back to the last commit: whole chunks only
            self._rows = 0
            self._unwritten.clear()
            raise
        if due:
            self.commit()
        if made:
            db.executescript("PRAGMA incremental_vacuum;")  # give back the staging table's pages
        return state_bytes

    def _take_unwritten(self) -> list[Any]:
        taken = list(self._unwritten.values())
        self._unwritten.clear()
        return taken

    def _write_checkpoints(self, chunks: list[Any]) -> int:
        """The chunk results' checkpoints (their state and pose as JSON); returns the bytes."""
        if not chunks:
            return 0
        rows = [(c.run_id, c.slot, json.dumps(c.state), json.dumps(c.pose)) for c in chunks]
        self.db.executemany("INSERT OR REPLACE INTO checkpoints VALUES (?,?,?,?)", rows)
        return sum(len(state) + len(pose) for _, _, state, pose in rows)

    def commit(self) -> None:
        """Commit the chunks saved since the last commit (see `save_progress`)."""
        self._write_checkpoints(self._take_unwritten())
        self.db.commit()
        self._committed = time.monotonic()
        self._rows = 0

    def _keep_best(self, run_id: int, size: int | None) -> None:
        """An ended run keeps its best `size` closed entries (None: all), best first by the
        algorithms' own total order: higher score, then the earlier reign, then the earlier
        closed; exactly the entries a bounded hall of fame keeps in memory."""
        if size is None:
            return
        self.db.execute(
            "DELETE FROM closed_reigns WHERE run_id = ? AND rowid NOT IN (SELECT rowid FROM"
            " closed_reigns WHERE run_id = ? ORDER BY score DESC, adopted_at, rowid LIMIT ?)",
            (run_id, run_id, size),
        )

    def _make_hall_of_fame(self) -> bool:
        """Every run's kept entries into `hall_of_fame`, numbered by (run, rank in its hall):
        the same numbers whatever the processes, the backend or the interruptions."""
        db = self.db
        offset = db.execute("SELECT COALESCE(MAX(entry_id), 0) FROM hall_of_fame").fetchone()[0]
        db.execute(
            "INSERT INTO hall_of_fame (entry_id, run_id, score, evaluations, adopted_at,"
            " ended_by, genome) SELECT ? + ROW_NUMBER() OVER (ORDER BY run_id, score DESC,"
            " adopted_at, rowid), run_id, score, evaluations, adopted_at, ended_by, genome"
            " FROM closed_reigns",
            (offset,),
        )
        return db.execute("DELETE FROM closed_reigns").rowcount > 0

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

    def hall_of_fame(self, algorithm: str, *, top: int | None = None) -> list[dict[str, Any]]:
        """The union of the hall of fame of every run of `algorithm`, best score first (only
        the best `top` read when given: a long run's hall holds hundreds of thousands)."""
        limit = -1 if not top else int(top)
        cur = self.db.execute(
            "SELECT h.entry_id, h.run_id, h.score, h.evaluations, h.adopted_at, h.ended_by, h.genome"
            " FROM hall_of_fame h JOIN runs r USING (run_id) WHERE r.algorithm = ?"
            " ORDER BY h.score DESC, h.run_id, h.adopted_at LIMIT ?",
            (algorithm, limit),
        )
        keys = ("entry_id", "run_id", "score", "evaluations", "adopted_at", "ended_by", "genome")
        entries = [dict(zip(keys, row, strict=True)) for row in cur.fetchall()]
        for e in entries:
            e["genome"] = self.genome(e["genome"], e["entry_id"])
        return entries

    def genome(self, value: bytes | str, entry_id: int, *, as_text: bool = False) -> Any:
        """A hall-of-fame entry's stored genome, decoded (with `as_text`: as the JSON text of
        a version-1 database, for exports); a clear error if it is damaged."""
        try:
            return genome_text(value) if as_text else decode_genome(value)
        except (ValueError, TypeError) as error:
            raise EmbevoError(
                f"{self.path}: the genome of hall-of-fame entry {entry_id} is not readable ({error})"
            ) from None

    def entry_genome(self, entry_id: int) -> list[Any]:
        """The decoded genome of hall-of-fame entry `entry_id` (reads that entry's alone)."""
        row = self.db.execute(
            "SELECT genome FROM hall_of_fame WHERE entry_id = ?", (entry_id,)
        ).fetchone()
        return self.genome(row[0], entry_id)

    def _remembered(self, key: tuple[Any, ...], read: Any) -> Any:
        """`read()`, or what it gave last time if the database has not changed since: no
        row changed through this connection (`total_changes`) and no other connection
        committed (`PRAGMA data_version`). A report asks for the same validation and
        hall-of-fame ids several times; each query costs milliseconds on a large hall.
        Inside a transaction (which may yet be rolled back) it always reads."""
        if self.db.in_transaction:
            return read()
        stamp = (self.db.total_changes, self.db.execute("PRAGMA data_version").fetchone()[0])
        held = self._memo.get(key)
        if held is not None and held[0] == stamp:
            return held[1]
        value = read()
        self._memo[key] = (stamp, value)
        return value

    def hall_of_fame_ids(self, algorithm: str, *, top: int | None = None) -> list[int]:
        """The entry ids of `hall_of_fame(algorithm, top=top)`, in its order (reads no genome)."""
        limit = -1 if not top else int(top)

        def read() -> list[int]:
            return [
                row[0]
                for row in self.db.execute(
                    "SELECT h.entry_id FROM hall_of_fame h JOIN runs r USING (run_id)"
                    " WHERE r.algorithm = ? ORDER BY h.score DESC, h.run_id, h.adopted_at LIMIT ?",
                    (algorithm, limit),
                )
            ]

        return list(self._remembered(("hall_of_fame_ids", algorithm, limit), read))

    def hall_of_fame_size(self, algorithm: str) -> int:
        """How many entries the hall of fame of `algorithm` holds (reads no genome)."""
        return self.db.execute(
            "SELECT COUNT(*) FROM hall_of_fame h JOIN runs r USING (run_id) WHERE r.algorithm = ?",
            (algorithm,),
        ).fetchone()[0]

    def hall_of_fame_ids_per_run(self, algorithm: str, *, top: int | None = None) -> list[int]:
        """The entry ids of each run's own best `top` (None or 0: all), run by run."""
        limit = -1 if not top else int(top)
        return [
            row[0]
            for row in self.db.execute(
                "SELECT entry_id FROM (SELECT h.entry_id, h.run_id, ROW_NUMBER() OVER"
                " (PARTITION BY h.run_id ORDER BY h.score DESC, h.adopted_at) AS rank"
                " FROM hall_of_fame h JOIN runs r USING (run_id) WHERE r.algorithm = ?)"
                " WHERE ? < 0 OR rank <= ? ORDER BY run_id, rank",
                (algorithm, limit, limit),
            )
        ]

    def final_champion_ids(self, algorithm: str) -> list[int]:
        """The entry id of each run's final champion (its reign ended with the run)."""
        return [
            row[0]
            for row in self.db.execute(
                "SELECT h.entry_id FROM hall_of_fame h JOIN runs r USING (run_id)"
                " WHERE r.algorithm = ? AND h.ended_by = 'end' ORDER BY h.run_id",
                (algorithm,),
            )
        ]

    def replace_validation(self, rows: list[tuple[int, str, float]], meta: dict[str, Any]) -> None:
        """A new validation in place of every earlier one, with its meta, in one transaction.
        The rows go in by entry id (each entry's poses in their order: a stable sort), the
        order of the table's key, where SQLite appends instead of inserting between pages
        (half the cost; every read goes by that key)."""
        with self.db:
            self.db.execute("DELETE FROM validation")
            self.insert_rows("INSERT INTO validation", 3, sorted(rows, key=itemgetter(0)))
            self.db.execute(
                "INSERT OR REPLACE INTO meta VALUES (?, ?)", ("validation", json.dumps(meta))
            )

    def validation(self, algorithm: str) -> list[tuple[int, float]]:
        """(entry_id, mean validation fitness over the poses) for each entry of `algorithm`
        the current validation covers. A database from before validations replaced each
        other may hold rows of an earlier, larger `--top`: only the best `top` of the last
        validation are read from it."""

        def read() -> list[tuple[int, float]]:
            rows = self.db.execute(
                "SELECT v.entry_id, AVG(v.fitness) FROM validation v JOIN hall_of_fame h USING (entry_id)"
                " JOIN runs r USING (run_id) WHERE r.algorithm = ? GROUP BY v.entry_id ORDER BY AVG(v.fitness) DESC",
                (algorithm,),
            ).fetchall()
            meta = self.get_meta("validation")
            if isinstance(meta, dict) and "covers" not in meta and meta.get("top"):
                covered = set(self.hall_of_fame_ids(algorithm, top=meta["top"]))
                rows = [row for row in rows if row[0] in covered]
            return rows

        return list(self._remembered(("validation", algorithm), read))

    def table_batches(
        self, name: str, size: int, *, raw: bool = False
    ) -> tuple[list[str], Iterator[list[tuple[Any, ...]]]]:
        """Column names and the rows of a table in natural-key order, `size` at a time. A
        genome is given as its JSON text (what every schema version exports), or as stored
        with `raw` (`decode_genome` reads either)."""
        if name not in NATURAL_KEYS:
            raise EmbevoError(f"unknown table {name!r}")
        cur = self.db.execute(f"SELECT * FROM {name} ORDER BY {NATURAL_KEYS[name]}")
        columns = [d[0] for d in cur.description]
        at = columns.index("genome") if "genome" in columns and not raw else None

        def batches() -> Iterator[list[tuple[Any, ...]]]:
            while rows := cur.fetchmany(size):
                yield rows if at is None else [self._genome_as_text(row, at) for row in rows]

        return columns, batches()

    def _genome_as_text(self, row: tuple[Any, ...], at: int) -> tuple[Any, ...]:
        """A `hall_of_fame` row (entry id first) with its genome at `at` as JSON text."""
        return (*row[:at], self.genome(row[at], row[0], as_text=True), *row[at + 1 :])

    def table(self, name: str) -> tuple[list[str], list[tuple[Any, ...]]]:
        """Column names and rows of a table, for export (genomes as JSON text)."""
        columns, batches = self.table_batches(name, 50_000)
        return columns, [row for rows in batches for row in rows]
