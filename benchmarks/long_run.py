"""Long runs: wall time, cost per slot and CPU time, database bytes per slot of `embevo run` by length.

The paper's protocol (`examples/paper.toml`) with one run per algorithm (two runs in all),
at 1,000, 10,000 and 100,000 slots per run, one process. A run's cost per slot should stay
flat as it grows (its chunks write only what changed and its algorithms stay in memory).

    .venv/bin/python benchmarks/long_run.py [--slots 1000 10000 100000] [--repeat 1]
        [--jobs 1] [--report]

`--report` also times `embevo validate --top 100` and `embevo report` on the longest run's
database. Prints a table; each number is the median over `--repeat` runs. The CPU time (of
the `embevo run` process and its workers) is the fairer measure on a shared machine; both
include the start-up (imports, loading the compiled simulator: about 2 s of wall time).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def database_bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.glob("results.sqlite*"))


def run_once(slots: int, jobs: int, out: Path) -> tuple[float, float, int]:
    """(wall seconds, CPU seconds, database bytes) of one `embevo run`."""
    command = [
        sys.executable, "-m", "embevo.cli.main", "run", str(ROOT / "examples" / "paper.toml"),
        "--set", "runs=1", "--set", f"slots={slots}", "--out", str(out), "--quiet",
        "--jobs", str(jobs),
    ]  # fmt: skip
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command, check=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return wall, cpu, database_bytes(out)


def timed(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slots", type=int, nargs="+", default=[1000, 10000, 100000])
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--report", action="store_true")
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores; examples/paper.toml, runs=1 (2 runs), --jobs {args.jobs}")
    print(
        f"{'slots/run':>10} {'wall s':>9} {'us/slot':>9} {'CPU s':>8} {'CPU us/slot':>12}"
        f" {'DB MB':>8} {'DB B/slot':>10}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        longest = None
        for slots in args.slots:
            walls, cpus, sizes = [], [], []
            for k in range(args.repeat):
                out = Path(tmp) / f"run-{slots}-{k}"
                wall, cpu, size = run_once(slots, args.jobs, out)
                walls.append(wall)
                cpus.append(cpu)
                sizes.append(size)
                longest = out
            wall, cpu = statistics.median(walls), statistics.median(cpus)
            size = statistics.median(sizes)
            total = 2 * slots  # slots of both runs
            print(
                f"{slots:>10,} {wall:>9.2f} {1e6 * wall / total:>9.1f} {cpu:>8.2f}"
                f" {1e6 * cpu / total:>12.1f} {size / 1e6:>8.2f} {size / total:>10.1f}"
            )
        peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        print(f"peak resident memory of any run: {peak_mb:.0f} MB")
        if args.report and longest is not None:
            cli = [sys.executable, "-m", "embevo.cli.main"]
            v = timed([*cli, "validate", str(longest), "--top", "100", "--quiet"])
            r = timed([*cli, "report", str(longest), "--quiet"])
            print(f"validate --top 100: {v:.1f} s, report: {r:.1f} s (longest run)")


if __name__ == "__main__":
    main()
