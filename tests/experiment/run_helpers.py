"""Helpers shared by the experiment tests."""

from __future__ import annotations

import contextlib
import json
import sqlite3
from pathlib import Path

from embevo.experiment.runner import execute
from embevo.experiment.store import Store


def results(folder: Path) -> dict:
    """An experiment's slots, hall of fame (without the entry ids, which follow the order
    of the writes) and runs, in a fixed order: equal for runs equal whatever the jobs or
    an interruption."""
    db = sqlite3.connect(folder / "results.sqlite")
    out = {
        "slots": db.execute("SELECT * FROM slots ORDER BY run_id, slot").fetchall(),
        "hall": db.execute(
            "SELECT run_id, score, evaluations, adopted_at, ended_by, genome FROM hall_of_fame"
            " ORDER BY run_id, adopted_at"
        ).fetchall(),
        "runs": db.execute(
            "SELECT algorithm, run_index, seed, start_x, start_y, start_heading, slots_done,"
            " finished FROM runs ORDER BY run_id"
        ).fetchall(),
    }
    db.close()
    return out


def execute_until(store: Store, *, jobs: int = 1, stop_after: int | None = None) -> None:
    """`execute` the experiment, interrupted as by Ctrl-C at its `stop_after`-th progress
    report (None: to its end)."""
    calls = []

    def progress(*_):
        calls.append(1)
        if stop_after is not None and len(calls) >= stop_after:
            raise KeyboardInterrupt

    with contextlib.suppress(KeyboardInterrupt):
        execute(store, jobs=jobs, progress=progress)


def reproduce_report(out: Path) -> dict:
    """A reproduce folder's report.json without its wall times (the rest is the same
    whatever ran it)."""
    data = json.loads((out / "report.json").read_text())
    data.pop("wall_seconds")
    for seed in data["per_seed"]:
        seed.pop("wall_seconds")
    return data
