"""Champion reigns read back from a run's slot rows: who ruled, from when, how long."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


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
    if any(row[2] in ("lifetime", "inactive") for row in slot_rows):
        # mEDEA: every genome runs for one lifetime (one slot), and none while inactive.
        return [Reign(row[1], row[1] + 1, 0) for row in slot_rows if row[2] != "inactive"]
    out: list[Reign] = []
    start, reevaluations = None, 0
    last_slot = -1
    for row in slot_rows:
        slot, event = row[1], row[4]
        last_slot = slot
        if event in ("initial", "adopted"):
            if start is not None:
                out.append(Reign(start, slot, reevaluations))
            start, reevaluations = slot, 0
        elif event in ("reevaluated", "restart"):
            reevaluations += 1
            if event == "restart":
                out.append(Reign(start, slot + 1, reevaluations))
                start, reevaluations = None, 0
    if start is not None:
        out.append(Reign(start, last_slot + 1, reevaluations))
    return out


def longest_reign(slot_rows: list[tuple]) -> Reign | None:
    """The longest reign (by slots; ties: the earlier one)."""
    all_reigns = reigns(slot_rows)
    return max(all_reigns, key=lambda r: (r.slots, -r.start)) if all_reigns else None


def longest_reign_run(store: Any, label: str) -> tuple[Reign, int, list[tuple]] | None:
    """(reign, run id, slot rows) of the longest champion reign over every run of `label`."""
    best = None
    for run in store.runs():
        if run["algorithm"] != label:
            continue
        rows = store.slot_rows(run["run_id"])
        reign = longest_reign(rows)
        if reign and (best is None or reign.slots > best[0].slots):
            best = (reign, run["run_id"], rows)
    return best
