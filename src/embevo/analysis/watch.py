"""A live terminal view of a running experiment, sweep or reproduce folder, or HIL run.

`embevo watch DIR` reads the databases while they are written, through read-only SQLite
connections (WAL readers never block the writer; nothing is written, no lock is taken),
about once a second. Each refresh reads only what is new: per run its slots done, the
champion's fitness summed into at most `BUCKETS` slot buckets per algorithm (the
sparkline), and its latest adoptions and restarts. It ends by itself when every run has
finished, or when nothing holds the folders' locks any more (the run was stopped).
"""

from __future__ import annotations

import os
import sqlite3
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from embevo.errors import EmbevoError

BUCKETS = 48  # the sparkline's width in characters
EVENTS = 8  # recent events shown
GRACE = 5.0  # seconds unlocked and without progress before a run counts as stopped
SPARKS = "▁▂▃▄▅▆▇█"
_SHOWN_EVENTS = ("adopted", "restart")


def sparkline(values: list[float | None]) -> str:
    """One character per value, scaled between the smallest and largest (None: a blank)."""
    known = [v for v in values if v is not None]
    if not known:
        return ""
    low, high = min(known), max(known)
    span = high - low
    top = len(SPARKS) - 1
    return "".join(
        " " if v is None else SPARKS[0 if span <= 0 else round((v - low) / span * top)]
        for v in values
    )


def _connect(path: Path) -> tuple[sqlite3.Connection, bool]:
    """A read-only connection (`mode=ro`): this view can never change the database. With no
    WAL file beside it (no writer since its last close), it is opened `immutable`, which
    leaves no -wal / -shm file behind; the second value says so (reopen once a WAL appears)."""
    from urllib.parse import quote

    frozen = not Path(f"{path}-wal").exists()
    mode = "mode=ro&immutable=1" if frozen else "mode=ro"
    uri = f"file:{quote(str(path.resolve()))}?{mode}"
    return sqlite3.connect(uri, uri=True, timeout=5.0), frozen


def _locked(folder: Path, held: set[tuple[int, int]] | None) -> bool | None:
    """Whether some process holds `folder`'s flock, read from /proc/locks (None: unknown).
    Reading it takes no lock, so a starting run is never refused because of this view."""
    if held is None:
        return None
    try:
        st = os.stat(folder)
    except OSError:
        return False
    return (st.st_dev, st.st_ino) in held


def _held_flocks() -> set[tuple[int, int]] | None:
    """(device, inode) of every file or folder flock-ed on this machine (None: not Linux)."""
    try:
        text = Path("/proc/locks").read_text()
    except OSError:
        return None
    held = set()
    for line in text.splitlines():
        parts = line.split()
        if "FLOCK" not in parts or "->" in parts:
            continue
        try:
            major, minor, inode = parts[parts.index("FLOCK") + 4].split(":")
            held.add((os.makedev(int(major, 16), int(minor, 16)), int(inode)))
        except (IndexError, ValueError):
            continue
    return held


@dataclass
class _Run:
    algorithm: str
    index: int
    slots_done: int = 0
    finished: bool = False
    read_to: int = 0  # slots below this are summed into the buckets


@dataclass
class Member:
    """One experiment being watched: its folder, label and what was read of it so far."""

    folder: Path
    label: str
    planned_slots: int  # every run's slots, from the config (0 until known)
    planned_runs: int
    db: sqlite3.Connection | None = None
    slots: int = 0  # a run's slots
    runs: dict[int, _Run] = field(default_factory=dict)
    hil: bool = False
    frozen: bool = False  # opened immutable (no writer then)
    fitness: str = "champion's fitness"  # what it sums, for the sparkline's title

    @property
    def done(self) -> int:
        return sum(r.slots_done for r in self.runs.values())

    @property
    def finished(self) -> bool:
        return (
            bool(self.runs)
            and len(self.runs) >= self.planned_runs
            and all(r.finished for r in self.runs.values())
        )


@dataclass
class View:
    """What the dashboard shows, updated in place by `refresh`."""

    folder: Path
    members: list[Member]
    buckets: dict[str, list[list[float]]] = field(default_factory=dict)  # label -> [sum, n]
    events: deque = field(default_factory=lambda: deque(maxlen=EVENTS))
    started: float = field(default_factory=time.monotonic)
    first_done: int | None = None
    last_progress: float = field(default_factory=time.monotonic)
    rate: float | None = None  # slots a second, measured while watching
    running: bool | None = None
    frames: int = 0

    @property
    def done(self) -> int:
        return sum(m.done for m in self.members)

    @property
    def planned(self) -> int:
        return sum(m.planned_slots for m in self.members)

    @property
    def finished(self) -> bool:
        return all(m.finished for m in self.members)


def _planned(config: Any) -> tuple[int, int]:
    runs = config["runs"] * config["robots"] * len(config.algorithms)
    return runs * config["slots"], runs


def open_view(folder: str | Path) -> View:
    """The experiments under `folder` (one, or a reproduce / sweep folder's every one)."""
    from embevo.experiment import sweep as sets
    from embevo.experiment.config import validate
    from embevo.experiment.store import DB_NAME

    folder = Path(folder)
    if not folder.is_dir():
        raise EmbevoError(f"{folder}: no such experiment folder")
    members = []
    if (folder / sets.PLAN).exists():
        plan = sets.load_plan(folder)
        for task in sets.tasks_of(folder, plan):
            slots, runs = _planned(validate(task.config, where=f"{folder} (cell {task.cell})"))
            params = plan["cells"][task.cell].get("params") or {}
            label = " ".join([f"{k}={v}" for k, v in params.items()] + [f"seed {task.seed}"])
            members.append(Member(Path(task.folder), label, slots, runs))
    elif (folder / DB_NAME).is_file():
        members.append(Member(folder, folder.name, 0, 0))
    else:
        raise EmbevoError(
            f"{folder}: no experiment here (expected {DB_NAME} or {sets.PLAN}; "
            "start one with `embevo run`)"
        )
    return View(folder, members)


def _attach(member: Member) -> bool:
    """Open `member`'s database once it exists and read its config; False while it does not."""
    import json

    from embevo.analysis.learning_curves import fitness_label
    from embevo.experiment.config import validate
    from embevo.experiment.store import DB_NAME

    path = member.folder / DB_NAME
    if member.db is not None and member.frozen and Path(f"{path}-wal").exists():
        member.db.close()  # a writer has started since: read what it writes
        member.db = None
    if member.db is not None:
        return True
    if not path.is_file() or path.stat().st_size == 0:
        return False
    try:
        db, frozen = _connect(path)
        rows = dict(db.execute("SELECT key, value FROM meta").fetchall())
    except sqlite3.DatabaseError as error:
        if "no such table" in str(error):
            return False  # being created
        raise EmbevoError(f"{path}: not a readable embevo database ({error})") from None
    if "config" not in rows:
        db.close()
        return False
    config = validate(json.loads(rows["config"]), where=f"{path} (its config)")
    member.db, member.frozen = db, frozen
    member.slots = config["slots"]
    member.fitness = fitness_label(config, "champion's fitness").replace("\n", " ")
    member.hil = any(key.startswith("hil") for key in rows)
    if not member.planned_runs:
        member.planned_slots, member.planned_runs = _planned(config)
    return True


def _read(view: View, member: Member) -> None:
    """What is new in `member`'s database since the last refresh."""
    assert member.db is not None
    db = member.db
    width = max(1, -(-member.slots // BUCKETS))
    new: list[tuple] = []
    with db:  # one read transaction: a consistent snapshot of the database
        db.execute("BEGIN")
        runs = db.execute(
            "SELECT run_id, algorithm, run_index, slots_done, finished FROM runs"
        ).fetchall()
        for run_id, algorithm, index, done, finished in runs:
            run = member.runs.setdefault(run_id, _Run(algorithm, index))
            run.slots_done, run.finished = int(done), bool(finished)
            if run.slots_done <= run.read_to:
                continue
            sums = view.buckets.setdefault(algorithm, [[0.0, 0] for _ in range(BUCKETS)])
            for bucket, total, count in db.execute(
                "SELECT slot / ?, SUM(champion_fitness), COUNT(champion_fitness) FROM slots"
                " WHERE run_id = ? AND slot >= ? AND slot < ? GROUP BY slot / ?",
                (width, run_id, run.read_to, run.slots_done, width),
            ):
                if bucket < BUCKETS and count:
                    sums[bucket][0] += total
                    sums[bucket][1] += count
            new.extend(
                (slot, member.label, algorithm, index, slot, event, champion)
                for slot, event, champion in db.execute(
                    "SELECT slot, event, champion_fitness FROM slots WHERE run_id = ? AND slot >= ?"
                    " AND slot < ? AND event IN (?, ?) ORDER BY slot DESC LIMIT ?",
                    (run_id, run.read_to, run.slots_done, *_SHOWN_EVENTS, EVENTS),
                )
            )
            run.read_to = run.slots_done
        if member.hil:  # runs join one at a time, each with its own length
            _hil_plan(member, db)
    view.events.extend(event[1:] for event in sorted(new)[-EVENTS:])  # oldest first


def _hil_plan(member: Member, db: sqlite3.Connection) -> None:
    """A HIL folder's plan is its runs so far, each of the slots its settings asked for."""
    import json

    asked = {}
    for key, value in db.execute("SELECT key, value FROM meta WHERE key LIKE 'hil-run:%'"):
        try:
            asked[int(key.partition(":")[2])] = int(json.loads(value)["settings"]["slots"])
        except (ValueError, KeyError, TypeError):
            continue
    member.planned_runs = len(member.runs)
    member.planned_slots = sum(asked.get(run_id, member.slots) for run_id in member.runs)


def refresh(view: View) -> None:
    """Read what is new in every database and update the rate, the time left and liveness."""
    before = view.done
    for member in view.members:
        if _attach(member):
            try:
                _read(view, member)
            except sqlite3.DatabaseError as error:
                raise EmbevoError(
                    f"{member.folder}: its database is not readable ({error})"
                ) from None
    now = time.monotonic()
    if view.first_done is None:
        view.first_done = view.done
    elif view.done > before:
        view.last_progress = now
        seconds = now - view.started
        if seconds > 0:
            view.rate = (view.done - view.first_done) / seconds
    held = _held_flocks()
    locks = [_locked(f, held) for f in [view.folder, *(m.folder for m in view.members)]]
    if any(lock is True for lock in locks):
        view.running = True
    elif any(lock is None for lock in locks) or any(m.hil for m in view.members):
        view.running = None  # unknown (a HIL run holds no lock): judged by its progress
    else:
        view.running = False
    view.frames += 1


def render(view: View, width: int = 100) -> Any:
    """The dashboard as one rich renderable."""
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    done, planned = view.done, view.planned
    status = (
        "finished"
        if view.finished
        else "running"
        if view.running
        else "not running"
        if view.running is False
        else "waiting for progress"
    )
    left = ""
    if not view.finished and view.rate:
        left = f", about {_duration((planned - done) / view.rate)} left"
    elif not view.finished and planned:
        left = ", time left: measuring"
    share = f" ({100 * done / planned:.0f}%)" if planned else ""
    head = Text(f"{view.folder}: {status}, {done:,} of {planned:,} slots done{share}{left}")
    runs = Table(title="slots done per run", title_justify="left", expand=False)
    several = len(view.members) > 1
    if several:
        runs.add_column("experiment")
    runs.add_column("algorithm")
    runs.add_column("runs finished", justify="right")
    runs.add_column("slots done per run (min / median / max)", justify="right")
    for member in view.members:
        by_algorithm: dict[str, list[_Run]] = {}
        for run in member.runs.values():
            by_algorithm.setdefault(run.algorithm, []).append(run)
        if not by_algorithm and several:
            runs.add_row(member.label, "-", "not started", "")
        for algorithm, rows in by_algorithm.items():
            counts = sorted(r.slots_done for r in rows)
            cells = [algorithm, f"{sum(r.finished for r in rows)} / {len(rows)}"]
            cells.append(
                f"{counts[0]} / {counts[len(counts) // 2]} / {counts[-1]} of {member.slots}"
            )
            runs.add_row(*([member.label] if several else []), *cells)
    what = view.members[0].fitness
    sparks = Table(title=f"{what} over slots, mean over runs", title_justify="left")
    sparks.add_column("algorithm")
    sparks.add_column("slots →", no_wrap=True)
    sparks.add_column("latest", justify="right")
    sparks.add_column("best", justify="right")
    for algorithm, sums in view.buckets.items():
        means = [s / n if n else None for s, n in sums]
        known = [m for m in means if m is not None]
        sparks.add_row(
            algorithm,
            sparkline(means),
            f"{known[-1]:.3f}" if known else "-",
            f"{max(known):.3f}" if known else "-",
        )
    events = Table(title="recent events", title_justify="left")
    if several:
        events.add_column("experiment")
    for name in ("algorithm", "run", "slot", "event", "champion fitness"):
        events.add_column(name, justify="right" if name in ("run", "slot") else "left")
    for label, algorithm, index, slot, event, champion in view.events:
        events.add_row(
            *([label] if several else []),
            algorithm,
            str(index),
            str(slot),
            event,
            "-" if champion is None else f"{champion:.3f}",
        )
    return Group(head, runs, sparks, events)


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


def watch(
    folder: str | Path,
    *,
    console: Any = None,
    interval: float = 1.0,
    idle: float = 60.0,
) -> View:
    """Show the dashboard until the run ends, its writer is gone, or Ctrl-C; returns the
    last view. `idle`: seconds without progress after which a run whose liveness cannot
    be told by a lock (a HIL run) counts as stopped."""
    from rich.console import Console
    from rich.live import Live

    console = console or Console()
    view = open_view(folder)
    refresh(view)
    try:
        with Live(render(view), console=console, auto_refresh=False) as live:
            while not view.finished:
                quiet = time.monotonic() - view.last_progress
                if view.running is False and quiet > GRACE or view.running is None and quiet > idle:
                    break  # stopped: nobody holds a lock (between a set's experiments too)
                time.sleep(interval)
                refresh(view)
                live.update(render(view), refresh=True)
    except KeyboardInterrupt:
        pass
    finally:
        console.print()
        for member in view.members:
            if member.db is not None:
                member.db.close()
    return view
