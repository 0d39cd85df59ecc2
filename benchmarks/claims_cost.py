"""The CPU of a reproduce's statistics alone: the claims judged from its seeds' summaries
(`report.judge_plan`: every selection rule, 2000 resamples of the runs per seed), as
`embevo reproduce` judges them when its seeds have ended.

Reads a finished reproduce folder (its `plan.json` and `seed-*/summary.json`), judges the
claims `--repeats` times in this process after one warm-up (which loads the compiled
rules from numba's cache) and prints the median CPU seconds, the core count and the load.
Usage: python benchmarks/claims_cost.py FOLDER [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="a finished `embevo reproduce` folder")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    from embevo.analysis.report import judge_plan

    plan = json.loads((args.folder / "plan.json").read_text())
    summaries = [json.loads(p.read_text()) for p in sorted(args.folder.glob("seed-*/summary.json"))]
    start = time.process_time()
    judge_plan(plan, summaries)
    first = time.process_time() - start
    load = os.getloadavg()[0]
    times = []
    for _ in range(args.repeats):
        start = time.process_time()
        judge_plan(plan, summaries)
        times.append(time.process_time() - start)
    print(
        f"cores {len(os.sched_getaffinity(0))}, load {load:.1f}; {len(summaries)} seeds:"
        f" the claims cost {statistics.median(times):.3f} s CPU (median of {args.repeats};"
        f" the first, with loading, {first:.3f} s)"
    )


if __name__ == "__main__":
    main()
