"""What examples/peers.toml finds, over several root seeds: each run's final champion
validated from the arena's reference poses, and the hall-of-fame validation medians.

    for S in 2009 2010 2011 2012 2013; do
      embevo run examples/peers.toml --set seed=$S --out runs/peers-$S && embevo report runs/peers-$S
    done
    python benchmarks/peers_summary.py runs/peers-2009 runs/peers-2010 ...

The final champion (the entry the run ended with) is what an algorithm leaves on the robot;
validating it from the same reference poses compares the algorithms on equal terms (their
halls of fame differ in size and meaning: the peers' hold every best-so-far candidate).
Prints two markdown tables:

* per algorithm, the median of its runs' final champions (mean validation fitness) in each
  seed, the mean of those per-seed medians with a 95% t interval across seeds (the seed is
  the unit: runs of one seed share its root), in how many seeds it beat online's median, and,
  over every run of every seed pooled, the median, quartiles and the Mann-Whitney p against
  the first algorithm;
* the hall-of-fame validation median that `embevo report` prints, per seed.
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


def _interval(values: list[float]) -> tuple[float, float, float]:
    """Mean and 95% t interval of per-seed values (no interval from one seed)."""
    from scipy import stats

    mean = float(np.mean(values))
    if len(values) < 2:
        return mean, float("nan"), float("nan")
    half = float(stats.t.ppf(0.975, len(values) - 1) * stats.sem(values))
    return mean, mean - half, mean + half


def main(folders: list[str]) -> None:
    from scipy.stats import mannwhitneyu

    per_seed: dict[str, list[list[float]]] = {}
    halls: dict[str, list[float]] = {}
    for folder in map(Path, folders):
        for label, values in final_champions(folder).items():
            per_seed.setdefault(label, []).append(values)
        for label, value in hall_medians(folder).items():
            halls.setdefault(label, []).append(value)
    print(f"{len(folders)} seeds: " + ", ".join(folders))
    print()
    first = next(iter(per_seed))
    base = [float(np.median(v)) for v in per_seed[first]]
    pooled_base = [x for v in per_seed[first] for x in v]
    print(
        "| algorithm | runs | final champion: median per seed | mean of seed medians"
        f" [95% CI] | seeds above {first} | pooled median (q1, q3) | Mann-Whitney p vs {first} |"
    )
    print("|---|---|---|---|---|---|---|")
    for label, seeds in per_seed.items():
        medians = [float(np.median(v)) for v in seeds]
        mean, low, high = _interval(medians)
        pooled = [x for v in seeds for x in v]
        q1, median, q3 = np.percentile(pooled, [25, 50, 75])
        above = (
            "-"
            if label == first
            else f"{sum(m > b for m, b in zip(medians, base, strict=True))}/{len(medians)}"
        )
        p = "-" if label == first else f"{mannwhitneyu(pooled, pooled_base).pvalue:.2g}"
        print(
            f"| {label} | {len(pooled)} | {', '.join(f'{m:.1f}' for m in medians)} |"
            f" {mean:.1f} [{low:.1f}, {high:.1f}] | {above} | {median:.1f} ({q1:.1f}, {q3:.1f}) | {p} |"
        )
    print()
    print("| algorithm | hall-of-fame validation median per seed | mean [95% CI] |")
    print("|---|---|---|")
    for label, values in halls.items():
        mean, low, high = _interval(values)
        print(
            f"| {label} | {', '.join(f'{v:.1f}' for v in values)} | {mean:.1f} [{low:.1f}, {high:.1f}] |"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
