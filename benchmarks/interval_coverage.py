"""Coverage of the claims' 95% intervals: the per-seed ones (a seed's resampled runs) and
the pooled one (across seeds), (a) on synthetic clustered data with a known effect and
(b) by drawing 10 of 30 real seeds of the maze.

(a) 10 seeds x 14 runs per algorithm x about 45 entries a run, within-run correlation 0.2
    (unit variance), the challenger shifted by a known effect; the difference of medians
    of every entry (rule `all`). Coverage: the share of intervals holding the effect.
(b) `embevo reproduce --seeds 30` (run here into --dir unless it holds one already); the
    30-seed pooled effect of each rule stands for the truth. Pooled coverage: the share
    of 10-of-30 draws whose pooled CI holds it; per-seed: the share of the 30 seeds whose
    own CI holds it. The truth is estimated from the same seeds, so (b) is only a check:
    drawn without replacement, 10 of 30 seeds vary about the 30-seed mean less than 10 new
    seeds would (by the finite-population factor 20/29 in variance), and a right 95%
    interval covers about 98%; drawn with replacement they vary as 10 new seeds would.
Goal (issue 23): 0.94 to 0.96. Numbers only: no scientific outcome is asserted.
Usage: python benchmarks/interval_coverage.py [--quick] [--only synthetic|real] [--dir DIR]
"""

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

# This file's name is that of the `coverage` package numba looks for: take its folder off
# the import path, so that numba finds the package (or none), never this script.
sys.path = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np  # noqa: E402

from embevo.analysis import selection as sel  # noqa: E402
from embevo.analysis.claims import (  # noqa: E402  # noqa: E402
    _statistics,
    _variance,
    bootstrap_rng,
    pooled_ci,
    seed_ci,
)


def _clustered(rng, rho, effect, runs=14, entries=45):
    pair = []
    for shift in (0.0, effect):
        sizes = rng.poisson(entries, runs).clip(5)
        run_list = []
        for n in sizes:
            values = rng.normal(0, np.sqrt(rho)) + rng.normal(0, np.sqrt(1 - rho), n) + shift
            run_list.append({"scores": list(-np.arange(n, dtype=float)), "values": list(values)})
        pair.append(sel.Runs.from_summary(run_list))
    return tuple(pair)


def _seed_numbers(base, chal, rule, top, rng, resamples):
    st = _statistics(base, chal, [rule], top, rng, resamples)[rule]["effect"]
    units = (base.n_runs + chal.n_runs) / 2
    return st[0], _variance(st[1:], units), seed_ci(st[0], st[1:], base.n_runs, chal.n_runs)


def synthetic(reps: int, resamples: int, rho: float = 0.2, effect: float = -0.3) -> None:
    rng = np.random.default_rng(2009)
    boot = bootstrap_rng(2009)
    per_seed_hits, pooled_hits, n_seeds = 0, 0, 0
    for _ in range(reps):
        est, var = [], []
        for _ in range(10):
            e, v, ci = _seed_numbers(*_clustered(rng, rho, effect), "all", 0, boot, resamples)
            est.append(e)
            var.append(v)
            per_seed_hits += ci[0] <= effect <= ci[1]
            n_seeds += 1
        low, high = pooled_ci(np.array(est), np.array(var))
        pooled_hits += low <= effect <= high
    print(
        f"(a) synthetic, rho {rho}, effect {effect}, {reps} x 10 seeds, {resamples} resamples: "
        f"per-seed coverage {per_seed_hits / n_seeds:.3f} ({n_seeds} intervals), "
        f"pooled coverage {pooled_hits / reps:.3f} ({reps} intervals)"
    )


def real(folder: Path, draws: int, resamples: int) -> None:
    if not (folder / "report.json").exists():
        start = time.perf_counter()
        cmd = [sys.executable, "-m", "embevo.cli.main", "reproduce", "--seeds", "30"]
        subprocess.run([*cmd, "--out", str(folder), "--quiet"], check=True)
        print(f"reproduce --seeds 30: {time.perf_counter() - start:.0f} s")
    from embevo.analysis.summary import summarise
    from embevo.experiment.sweep import finished_summaries, load_plan

    plan = load_plan(folder)
    summaries = dict(finished_summaries(folder, plan, summarise))[0]
    rules = sel.parse_selection(plan["cells"][0]["config"]["validation"]["selection"])
    boot = bootstrap_rng(2009)
    rng = np.random.default_rng(30)
    for rule in rules:
        numbers = [
            _seed_numbers(
                sel.Runs.from_summary(s["runs"]["online"]),
                sel.Runs.from_summary(s["runs"]["restart"]),
                rule,
                s["validation_top"],
                boot,
                resamples,
            )
            for s in summaries
        ]
        est = np.array([n[0] for n in numbers])
        var = np.array([n[1] for n in numbers])
        truth = est.mean()
        per_seed = np.mean([n[2][0] <= truth <= n[2][1] for n in numbers])
        hits = {False: 0, True: 0}
        for replace in hits:
            for _ in range(draws):
                pick = rng.choice(len(est), 10, replace=replace)
                low, high = pooled_ci(est[pick], var[pick])
                hits[replace] += low <= truth <= high
        print(
            f"(b) maze, {len(est)} seeds, rule {rule}: 30-seed effect {truth:.2f}; per-seed "
            f"coverage {per_seed:.3f}; pooled coverage {hits[False] / draws:.3f} drawing 10 of "
            f"30 without replacement, {hits[True] / draws:.3f} with ({draws} draws each); "
            f"between-seed sd {est.std(ddof=1):.2f}, mean within-seed sd "
            f"{np.sqrt(var.mean()):.2f}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer replications and resamples")
    parser.add_argument("--only", choices=("synthetic", "real"))
    parser.add_argument("--dir", default="runs/coverage-30", help="the 30-seed reproduce folder")
    args = parser.parse_args()
    print(f"cores {len(os.sched_getaffinity(0))}")
    reps, resamples = (40, 400) if args.quick else (200, 1000)
    if args.only in (None, "synthetic"):
        synthetic(reps, resamples)
    if args.only in (None, "real"):
        real(Path(args.dir), 200, resamples)


if __name__ == "__main__":
    main()
