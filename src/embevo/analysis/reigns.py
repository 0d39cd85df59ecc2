"""Champion reigns read back from a run's slot rows: who ruled, from when, how long.

`reigns` walks a run's rows in Python with the core's own `next_reign` (the definition the
algorithms use, and what tests compare with);
`longest_reign_of_run` finds the same longest reign in SQL, reading no row into Python,
so that a report on a run of a million slots takes a fraction of a second and a bounded
amount of memory (SQLite's own page cache).
"""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass
from typing import Any

from embevo.contract import ENDED_RESTART, KIND_INACTIVE, KIND_LIFETIME
from embevo.core.online import next_reign


@dataclass(frozen=True)
class Reign:
    start: int  # slot of the champion's first evaluation
    end: int  # first slot after the reign
    reevaluations: int

    @property
    def slots(self) -> int:
        return self.end - self.start


def reigns(slot_rows: list[tuple]) -> list[Reign]:
    """The reigns of one run, from its rows (run_id, slot, kind, fitness, event, ...)."""
    if any(row[2] in (KIND_LIFETIME, KIND_INACTIVE) for row in slot_rows):
        # mEDEA: every genome runs for one lifetime (one slot), and none while inactive.
        return [Reign(row[1], row[1] + 1, 0) for row in slot_rows if row[2] != KIND_INACTIVE]
    out: list[Reign] = []
    reign = None
    last_slot = -1
    for row in slot_rows:
        slot, fitness, event = row[1], row[3], row[4]
        last_slot = slot
        reign, closed = next_reign(reign, event, None, fitness, slot)
        if closed is not None:  # a replaced reign ends at this slot, a restarted one after it
            end = slot + 1 if closed.ended_by == ENDED_RESTART else slot
            out.append(Reign(closed.adopted_at, end, closed.evaluations - 1))
    if reign is not None:
        out.append(Reign(reign.adopted_at, last_slot + 1, reign.evaluations - 1))
    return out


def longest_reign(slot_rows: list[tuple]) -> Reign | None:
    """The longest reign (by slots; ties: the earlier one)."""
    all_reigns = reigns(slot_rows)
    return max(all_reigns, key=lambda r: (r.slots, -r.start)) if all_reigns else None


# `next_reign`'s definition, in SQL (tests hold the two equal): a reign starts at an
# 'initial' or 'adopted' row and ends at the next such row (that slot is the next reign's),
# or just after a 'restart' row, or after the run's last slot.
_LONGEST = """
WITH bounds AS (
    SELECT slot, event, LEAD(slot) OVER w AS next_slot, LEAD(event) OVER w AS next_event
    FROM slots WHERE run_id = :run AND event IN ('initial', 'adopted', 'restart')
    WINDOW w AS (ORDER BY slot)),
reigns AS (
    SELECT slot AS start, CASE WHEN next_event IS NULL THEN :last + 1
        WHEN next_event = 'restart' THEN next_slot + 1 ELSE next_slot END AS end
    FROM bounds WHERE event IN ('initial', 'adopted'))
SELECT start, end FROM reigns ORDER BY end - start DESC, start LIMIT 1
"""


def longest_reign_of_run(db: sqlite3.Connection, run_id: int) -> Reign | None:
    """`longest_reign` of one run's rows, computed in SQL."""
    last = db.execute("SELECT MAX(slot) FROM slots WHERE run_id = ?", (run_id,)).fetchone()[0]
    if last is None:
        return None
    medea = db.execute(
        "SELECT EXISTS (SELECT 1 FROM slots WHERE run_id = ? AND kind IN ('lifetime', 'inactive'))",
        (run_id,),
    ).fetchone()[0]
    if medea:  # one lifetime a reign: the first active slot is the earliest longest one
        first = db.execute(
            "SELECT MIN(slot) FROM slots WHERE run_id = ? AND kind != 'inactive'", (run_id,)
        ).fetchone()[0]
        return None if first is None else Reign(first, first + 1, 0)
    found = db.execute(_LONGEST, {"run": run_id, "last": last}).fetchone()
    if found is None:
        return None
    start, end = found
    reevaluations = db.execute(
        "SELECT COUNT(*) FROM slots WHERE run_id = ? AND slot > ? AND slot < ?"
        " AND event IN ('reevaluated', 'restart')",
        (run_id, start, end),
    ).fetchone()[0]
    return Reign(start, end, reevaluations)


def longest_reign_run(store: Any, label: str) -> tuple[Reign, int] | None:
    """(reign, run id) of the longest champion reign over every run of `label` (ties: the
    earlier run, then the earlier reign)."""
    best = None
    for run in store.runs():
        if run["algorithm"] != label:
            continue
        reign = longest_reign_of_run(store.db, run["run_id"])
        if reign and (best is None or reign.slots > best[0].slots):
            best = (reign, run["run_id"])
    return best
