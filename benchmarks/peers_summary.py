"""What examples/peers.toml finds, over several root seeds: each run's final champion
validated from the arena's reference poses, and the hall-of-fame validation medians.

    python benchmarks/peers_summary.py runs/peers-2009 runs/peers-1 runs/peers-2

The final champion (the entry the run ended with) is what an algorithm leaves on the robot;
validating it from the same reference poses compares the algorithms on equal terms (their
halls of fame differ in size and meaning: the peers' hold every best-so-far candidate).
Prints a markdown table: per algorithm, the median (and quartiles) over every run of every
seed of the final champion's mean validation fitness, and the mean over seeds of the
hall-of-fame validation median that `embevo report` prints.
"""

from __future__ import annotations

import json
import sqlite3
import sys
from pathlib import Path

import numpy as np

from embevo.experiment.runner import arena_and_robot, brain
from embevo.experiment.store import Store
from embevo.experiment.validate import validation_fitness


def final_champions(folder: Path) -> dict[str, list[float]]:
    """Per algorithm label, the mean validation fitness of each run's final champion."""
    with Store(folder) as store:
        config = store.config()
    arena, robot = arena_and_robot(config["arena"], config["robot"])
    db = sqlite3.connect(folder / "results.sqlite")
    rows = db.execute(
        "SELECT r.algorithm, h.genome FROM hall_of_fame h JOIN runs r USING (run_id)"
        " WHERE h.ended_by = 'end' ORDER BY r.algorithm, r.run_index"
    ).fetchall()
    db.close()
    out: dict[str, list[float]] = {}
    for label in config.algorithms:
        genomes = np.array([json.loads(g) for a, g in rows if a == label], dtype=np.float64)
        if len(genomes):
            fitness = validation_fitness(
                arena, robot, genomes, steps=config["validation"]["steps"], brain=brain(config)
            )
            out[label] = fitness.mean(axis=1).tolist()
    return out


def hall_medians(folder: Path) -> dict[str, float]:
    db = sqlite3.connect(folder / "results.sqlite")
    rows = db.execute(
        "SELECT r.algorithm, AVG(v.fitness) FROM validation v JOIN hall_of_fame h USING (entry_id)"
        " JOIN runs r USING (run_id) GROUP BY v.entry_id"
    ).fetchall()
    db.close()
    by: dict[str, list[float]] = {}
    for label, value in rows:
        by.setdefault(label, []).append(value)
    return {label: float(np.median(values)) for label, values in by.items()}


def main(folders: list[str]) -> None:
    finals: dict[str, list[float]] = {}
    halls: dict[str, list[float]] = {}
    for folder in map(Path, folders):
        for label, values in final_champions(folder).items():
            finals.setdefault(label, []).extend(values)
        for label, value in hall_medians(folder).items():
            halls.setdefault(label, []).append(value)
    print(f"{len(folders)} seeds: " + ", ".join(folders))
    print()
    from scipy.stats import mannwhitneyu

    first = next(iter(finals))
    print(
        "| algorithm | runs | final champion: median | q1 | q3 | Mann-Whitney p vs"
        f" {first} | hall-of-fame validation median (mean over seeds) |"
    )
    print("|---|---|---|---|---|---|---|")
    for label, values in finals.items():
        q1, median, q3 = np.percentile(values, [25, 50, 75])
        hall = np.mean(halls.get(label, [np.nan]))
        p = "-" if label == first else f"{mannwhitneyu(values, finals[first]).pvalue:.3g}"
        print(
            f"| {label} | {len(values)} | {median:.1f} | {q1:.1f} | {q3:.1f} | {p} | {hall:.1f} |"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
