"""The summary of one finished, validated experiment of a sweep or reproduce
(`summary.json`), given to `embevo.experiment.sweep` by its callers."""

from __future__ import annotations

from typing import Any

from embevo.analysis.report import build_report
from embevo.analysis.selection import run_data
from embevo.experiment.validate import current_validation


def summarise(store: Any) -> dict[str, Any]:
    """What the claims and the tables need of one finished, validated experiment: its
    report, each run's hall-of-fame size, the paper's selection of validation values, and
    each run's hall of fame with its current validation (`runs`: the claims resample runs)."""
    config = store.config()
    meta = store.get_meta("validation") or {}
    runs = {label: run_data(store, label) for label in config.algorithms}
    return {
        "seed": config["seed"],
        "report": build_report(store),
        # each run's hall-of-fame size: its entries in `runs` (no genome read)
        "hall_of_fame_per_run": {
            label: [len(run["scores"]) for run in runs[label]] for label in config.algorithms
        },
        "validation": {label: current_validation(store, label) for label in config.algorithms},
        "validation_top": meta.get("top", config["validation"]["top"]),
        "validation_meta": meta,
        "runs": runs,
    }
