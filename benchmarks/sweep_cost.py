"""What a sweep cell costs, at two sizes: wall seconds, disk and peak memory per cell.

Runs `embevo sweep` on a small protocol (a config of 2 runs x 60 slots per algorithm, 2
seeds per cell) with a grid of N1 and of N2 cells, each in a fresh process, and prints per
size the wall time, seconds per cell, disk per cell and the sweeping process's peak RSS
(its children's too). Cost in proportion means the per-cell numbers stay about the same
and the peak memory does not grow with N.
Usage: python benchmarks/sweep_cost.py [--cells 4 16] [--jobs 2]
"""

import argparse
import os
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


def measure(cells: int, jobs: int, folder: Path) -> dict:
    config = folder / "cost.toml"
    config.write_text(CONFIG)
    values = ",".join(str(3 + k) for k in range(cells))
    command = [sys.executable, "-m", "embevo.cli.main", "sweep", str(config)]
    command += ["--grid", f"algorithms.restart.restart_after={values}", "--seeds", "2"]
    command += ["--out", str(folder / "out"), "--jobs", str(jobs), "--quiet"]
    script = (
        "import resource, subprocess, sys, time;"
        "t = time.perf_counter(); subprocess.run(sys.argv[1:], check=True);"
        "print(time.perf_counter() - t, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
    )
    out = subprocess.run(
        [sys.executable, "-c", script, *command], capture_output=True, text=True, check=True
    )
    wall, rss_kb = out.stdout.split()
    disk = sum(p.stat().st_size for p in (folder / "out").rglob("*") if p.is_file())
    return {"cells": cells, "wall": float(wall), "disk": disk, "rss_mb": int(rss_kb) / 1024}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, nargs=2, default=[4, 16])
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    print(f"cores {os.cpu_count()}, load {os.getloadavg()[0]:.1f}, jobs {args.jobs}")
    for n in args.cells:
        with tempfile.TemporaryDirectory() as tmp:
            r = measure(n, args.jobs, Path(tmp))
        print(
            f"{r['cells']:4d} cells: {r['wall']:6.1f} s wall, {r['wall'] / n:5.2f} s/cell, "
            f"{r['disk'] / n / 1e3:6.0f} KB/cell, peak RSS of one process {r['rss_mb']:.0f} MB"
        )


if __name__ == "__main__":
    main()
