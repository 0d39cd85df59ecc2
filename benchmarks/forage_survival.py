"""Foraging swarms: does mEDEA keep its robots alive longer than random genomes do?

A swarm of `--robots` robots shares the `forage` task's arena (energy items to find and
eat, an energy that runs down as a robot moves; a robot at zero energy stops and takes no
part in mEDEA's exchange until it eats again). Two algorithms, each over the same
`--seeds` root seeds:

- `medea`: mEDEA (genomes spread by radio, a mutated copy of one heard genome per lifetime);
- `random`: every robot runs a fresh uniformly random genome each slot (in the genes'
  range, [-4, 4)), the baseline of no evolution at all.

Both run through the experiment's own swarm code (`embevo.experiment.swarm.SwarmBatch`,
one slot per chunk). After every slot it counts the robots with energy left
(`world.alive`); a swarm's *alive-robot-slots* is that count summed over its slots, printed
as a share of robots x slots. Per seed both shares and their difference; then, over the
seeds, the mean of each and of the paired difference with a 95% t interval. It reports
what it measures, whatever the outcome: it is a benchmark, never a test.

    .venv/bin/python benchmarks/forage_survival.py [--seeds 10] [--robots 10] [--slots 200]
        [--recovery 20] [--evaluation 40] [--radio 3.0] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = str(Path(__file__).resolve().parent)
GENE_RANGE = (-4.0, 4.0)  # the core algorithms' default gene range


class RandomGenomes:
    """The baseline: a fresh uniform genome every slot, drawn from its own seed (the
    algorithm protocol of embevo.experiment.algorithms, checkpointed by replay)."""

    def __init__(self, n_genes: int, seed: int) -> None:
        self.n_genes = n_genes
        self.rng = np.random.default_rng(seed)
        self.told = 0

    def ask(self) -> list[float]:
        return self.rng.uniform(*GENE_RANGE, self.n_genes).tolist()

    def tell(self, fitness: float) -> str:
        self.told += 1
        return "initial" if self.told == 1 else "rejected"


def alive_shares(config_data: dict[str, Any], label: str, folder: Path) -> list[float]:
    """Each swarm of `label`: its alive-robot-slots as a share of robots x slots."""
    from embevo.experiment.config import validate
    from embevo.experiment.planning import pending_chunks
    from embevo.experiment.runner import new_experiment
    from embevo.experiment.swarm import SwarmBatch

    config = validate(config_data, where="forage benchmark")
    with new_experiment(folder, config) as store:
        chunks = [c for c in pending_chunks(store) if c.label == label]
    swarms: dict[int | None, list] = {}
    for chunk in chunks:
        swarms.setdefault(chunk.swarm, []).append(chunk)
    shares = []
    for members in swarms.values():
        batch = SwarmBatch(config, sorted(members, key=lambda c: c.robot))
        alive = 0
        while not batch.done:
            batch.advance()  # one slot: checkpoint_every is 1
            alive += int(batch.world.alive.sum())
        shares.append(alive / (len(members) * config["slots"]))
    return shares


def interval(values: list[float]) -> tuple[float, float, float]:
    """Mean and 95% t interval (the seed is the unit)."""
    from scipy import stats

    mean = statistics.fmean(values)
    if len(values) < 2:
        return mean, float("nan"), float("nan")
    half = stats.t.ppf(0.975, len(values) - 1) * statistics.stdev(values) / len(values) ** 0.5
    return mean, mean - half, mean + half


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="root seeds 2011.. (10)")
    parser.add_argument("--robots", type=int, default=10, help="robots per swarm (10)")
    parser.add_argument("--slots", type=int, default=200, help="slots per run (200)")
    parser.add_argument("--recovery", type=int, default=20, help="recovery steps (20)")
    parser.add_argument("--evaluation", type=int, default=40, help="evaluation steps (40)")
    parser.add_argument("--radio", type=float, default=3.0, help="radio range in m (3.0)")
    parser.add_argument("--json", action="store_true", help="print the numbers as JSON")
    args = parser.parse_args()
    import numba  # noqa: F401  (before this folder is on the path while a plugin imports)

    os.environ.setdefault("EMBEVO_PLUGINS", HERE)  # RandomGenomes, by name
    base = {
        "name": "forage-survival",
        "task": "forage",
        "runs": 1,
        "robots": args.robots,
        "slots": args.slots,
        "recovery_steps": args.recovery,
        "evaluation_steps": args.evaluation,
        "radio_range": args.radio,
        "checkpoint_every": 1,
    }
    algorithms = {
        "medea": {"type": "medea"},
        "random": {"type": "forage_survival:RandomGenomes"},
    }
    rows = []
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.seeds):
            seed = 2011 + k
            row: dict[str, Any] = {"seed": seed}
            for label, spec in algorithms.items():
                data = {**base, "seed": seed, "algorithms": {label: spec}}
                (share,) = alive_shares(data, label, Path(tmp) / f"{label}-{seed}")
                row[label] = share
            row["difference"] = row["medea"] - row["random"]
            rows.append(row)
            if not args.json:
                print(
                    f"seed {seed}: alive robot-slots medea {row['medea']:.1%},"
                    f" random {row['random']:.1%}, difference {row['difference']:+.1%}",
                    flush=True,
                )
    summary = {
        key: dict(
            zip(("mean", "ci95_low", "ci95_high"), interval([r[key] for r in rows]), strict=True)
        )
        for key in ("medea", "random", "difference")
    }
    out = {
        "protocol": {**base, "seeds": [r["seed"] for r in rows]},
        "per_seed": rows,
        "summary": summary,
        "wall_seconds": time.perf_counter() - started,
        "cpus": os.cpu_count(),
        "load_average": os.getloadavg(),
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(
        f"{args.seeds} seeds, {args.robots} robots x {args.slots} slots of"
        f" {args.recovery}+{args.evaluation} steps, radio {args.radio} m"
        f" ({out['wall_seconds']:.0f} s on {out['cpus']} cores, load {out['load_average'][0]:.1f}):"
    )
    for key, what in (
        ("medea", "mEDEA"),
        ("random", "random genomes"),
        ("difference", "mEDEA - random"),
    ):
        s = summary[key]
        print(
            f"  {what}: mean alive robot-slots {s['mean']:.1%},"
            f" 95% CI [{s['ci95_low']:.1%}, {s['ci95_high']:.1%}]"
        )


if __name__ == "__main__":
    main()
