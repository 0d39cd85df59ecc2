"""What a sweep cell costs, at two sizes: wall seconds, disk and peak memory per cell, and
the CPU per experiment against a lone experiment's.

Runs `embevo sweep` on a small protocol (a config of 2 runs x 60 slots per algorithm, 2
seeds per cell) with a grid of N1 and of N2 cells, each in a fresh process, and prints per
size the wall time, seconds per cell, disk per cell and the sweeping process's peak RSS
(its children's too). Cost in proportion means the per-cell numbers stay about the same
and the peak memory does not grow with N. A lone experiment is the same config run,
validated and summarised by itself in a fresh interpreter (what a sweep does for each of
its experiments, without the sweep: `--lone` repeats, the median); the sweep's CPU (all
its processes) per experiment is printed as a ratio to it (issue 28: at most 1.1).
Usage: python benchmarks/sweep_cost.py [--cells 4 16] [--jobs 2] [--lone 3]
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

CONFIG = """name = "cost"
seed = 1
runs = 2
slots = 60
recovery_steps = 30
evaluation_steps = 30
[validation]
top = 20
steps = 60
[algorithms.online]
type = "online"
[algorithms.restart]
type = "restart"
"""


SEEDS = 2  # per cell


def measure(cells: int, jobs: int, folder: Path) -> dict:
    config = folder / "cost.toml"
    config.write_text(CONFIG)
    values = ",".join(str(3 + k) for k in range(cells))
    command = [sys.executable, "-m", "embevo.cli.main", "sweep", str(config)]
    command += ["--grid", f"algorithms.restart.restart_after={values}", "--seeds", str(SEEDS)]
    command += ["--out", str(folder / "out"), "--jobs", str(jobs), "--quiet"]
    wall, cpu, rss_kb = timed(command)
    disk = sum(p.stat().st_size for p in (folder / "out").rglob("*") if p.is_file())
    return {"cells": cells, "wall": wall, "cpu": cpu, "disk": disk, "rss_mb": rss_kb / 1024}


def timed(command: list[str]) -> tuple[float, float, int]:
    """(wall s, CPU s of it and its children, peak RSS KB of one process) of a command."""
    script = (
        "import resource, subprocess, sys, time;"
        "t = time.perf_counter(); subprocess.run(sys.argv[1:], check=True);"
        "r = resource.getrusage(resource.RUSAGE_CHILDREN);"
        "print(time.perf_counter() - t, r.ru_utime + r.ru_stime, r.ru_maxrss)"
    )
    out = subprocess.run(
        [sys.executable, "-c", script, *command], capture_output=True, text=True, check=True
    )
    wall, cpu, rss_kb = out.stdout.split()
    return float(wall), float(cpu), int(rss_kb)


LONE = """
import sys, tomllib
from embevo.analysis.summary import summarise
from embevo.experiment.config import validate
from embevo.experiment.sweep import Task, run_task
config = validate(tomllib.loads(open(sys.argv[1]).read()), where=sys.argv[1])
run_task(Task(0, config["seed"], sys.argv[2], config.to_dict()), summarise)
"""


def lone(folder: Path) -> float:
    """CPU seconds of one experiment of the sweep's config, alone in a fresh interpreter."""
    config = folder / "cost.toml"
    config.write_text(CONFIG)
    return timed([sys.executable, "-c", LONE, str(config), str(folder / "lone")])[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, nargs=2, default=[4, 16])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--lone", type=int, default=3, help="lone experiments to time")
    args = parser.parse_args()
    print(f"cores {os.cpu_count()}, load {os.getloadavg()[0]:.1f}, jobs {args.jobs}")
    alone = []
    for _ in range(args.lone):
        with tempfile.TemporaryDirectory() as tmp:
            alone.append(lone(Path(tmp)))
    one = statistics.median(alone) if alone else float("nan")
    print(f"a lone experiment: {one:.2f} s CPU (median of {len(alone)})")
    for n in args.cells:
        with tempfile.TemporaryDirectory() as tmp:
            r = measure(n, args.jobs, Path(tmp))
        per = r["cpu"] / (n * SEEDS)
        print(
            f"{r['cells']:4d} cells: {r['wall']:6.1f} s wall, {r['wall'] / n:5.2f} s/cell, "
            f"{r['disk'] / n / 1e3:6.0f} KB/cell, peak RSS of one process {r['rss_mb']:.0f} MB, "
            f"{per:.2f} s CPU per experiment ({per / one:.2f}x a lone one)"
        )


if __name__ == "__main__":
    main()
