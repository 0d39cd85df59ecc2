"""Wall time of `embevo reproduce --quick` and of the default `embevo reproduce` (10 seeds).

Each is run --repeats times in a fresh process, after one warm-up run that fills the
kernel cache; prints the median wall time, the CPU time (user + system of the process and
its workers) and the load average before and after, with the core count: on a shared
machine the wall time is the others' load as much as ours, the CPU time is not.
Goals (issue 10): --quick < 20 s; the default < 60 s on 2 cores with a warm kernel cache.
Usage: python benchmarks/reproduce_time.py [--repeats 3] [--only quick|default]
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile

TIMER = (
    "import resource, subprocess, sys, time;"
    "t = time.perf_counter(); subprocess.run(sys.argv[1:], check=True);"
    "r = resource.getrusage(resource.RUSAGE_CHILDREN);"
    "print(time.perf_counter() - t, r.ru_utime + r.ru_stime)"
)


def once(extra: list[str]) -> tuple[float, float]:
    with tempfile.TemporaryDirectory() as tmp:
        command = [sys.executable, "-m", "embevo.cli.main", "reproduce", "--quiet"]
        command += ["--out", os.path.join(tmp, "r"), *extra]
        out = subprocess.run(
            [sys.executable, "-c", TIMER, *command], capture_output=True, text=True, check=True
        )
    wall, cpu = out.stdout.split()
    return float(wall), float(cpu)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--only", choices=("quick", "default"))
    args = parser.parse_args()
    cases = {"quick": ["--quick"], "default": []}
    if args.only:
        cases = {args.only: cases[args.only]}
    print(f"cores {len(os.sched_getaffinity(0))}")
    for name, extra in cases.items():
        once(extra)  # warm-up: the kernel cache
        load = os.getloadavg()[0]
        runs = [once(extra) for _ in range(args.repeats)]
        walls, cpus = zip(*runs, strict=True)
        print(
            f"reproduce {name}: wall median {statistics.median(walls):.1f} s "
            f"(runs {', '.join(f'{w:.1f}' for w in walls)}), CPU median {statistics.median(cpus):.1f} s, "
            f"load {load:.1f} -> {os.getloadavg()[0]:.1f}"
        )


if __name__ == "__main__":
    main()
