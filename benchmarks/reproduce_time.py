"""Wall time of `embevo reproduce --quick` and of the default `embevo reproduce` (10 seeds).

Each is run --repeats times in a fresh process, after one warm-up run that fills the
kernel cache; prints the median wall time, the CPU time (user + system of the process and
its workers), the cores busy on average (CPU / wall) and the load average before and
after, with the core count: on a shared machine the wall time is the others' load as much
as ours, the CPU time is not.

`--base COMMIT` times that revision too (its `src/` exported to a temporary folder, run by
the same interpreter), the two interleaved run by run, so that both see the same machine:
compare them by their ratio, not with a number measured at another time.
Goals (issue 28): the default at most 5 s and --quick at most 1.5 s on 2 idle cores, warm.
Usage: python benchmarks/reproduce_time.py [--repeats 3] [--only quick|default] [--base COMMIT]
"""

import argparse
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
TIMER = (
    "import resource, subprocess, sys, time;"
    "t = time.perf_counter(); subprocess.run(sys.argv[1:], check=True);"
    "r = resource.getrusage(resource.RUSAGE_CHILDREN);"
    "print(time.perf_counter() - t, r.ru_utime + r.ru_stime)"
)


def once(extra: list[str], src: Path | None = None) -> tuple[float, float]:
    """(wall, CPU) seconds of one reproduce; `src`: the package folder to run (else the
    installed one)."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src)
    with tempfile.TemporaryDirectory() as tmp:
        command = [sys.executable, "-m", "embevo.cli.main", "reproduce", "--quiet"]
        command += ["--out", os.path.join(tmp, "r"), *extra]
        out = subprocess.run(
            [sys.executable, "-c", TIMER, *command],
            capture_output=True,
            text=True,
            check=True,
            env=env,
        )
    wall, cpu = out.stdout.split()
    return float(wall), float(cpu)


def export(commit: str, into: Path) -> Path:
    """`src/` of `commit` written under `into`; the folder to put on PYTHONPATH."""
    archive = into / "src.tar"
    with open(archive, "wb") as f:
        subprocess.run(["git", "-C", str(REPO), "archive", commit, "src"], stdout=f, check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(into, filter="data")
    return into / "src"


def line(name: str, runs: list[tuple[float, float]], load: float) -> str:
    walls, cpus = zip(*runs, strict=True)
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    return (
        f"{name}: wall median {wall:.2f} s (runs {', '.join(f'{w:.2f}' for w in walls)}), "
        f"CPU median {cpu:.2f} s, {cpu / wall:.2f} cores busy, "
        f"load {load:.1f} -> {os.getloadavg()[0]:.1f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--only", choices=("quick", "default"))
    parser.add_argument("--base", metavar="COMMIT", help="time this revision too, interleaved")
    args = parser.parse_args()
    cases = {"quick": ["--quick"], "default": []}
    if args.only:
        cases = {args.only: cases[args.only]}
    print(f"cores {len(os.sched_getaffinity(0))}")
    with tempfile.TemporaryDirectory() as tmp:
        sides: dict[str, Path | None] = {"new": None}
        if args.base:
            sides = {"base": export(args.base, Path(tmp)), "new": None}
        for name, extra in cases.items():
            for src in sides.values():
                once(extra, src)  # warm-up: the kernel cache
            load = os.getloadavg()[0]
            runs: dict[str, list[tuple[float, float]]] = {side: [] for side in sides}
            for _ in range(args.repeats):
                for side, src in sides.items():
                    runs[side].append(once(extra, src))
            for side in sides:
                label = f"reproduce {name}" + (f" ({side})" if args.base else "")
                print(line(label, runs[side], load))
            if args.base:
                ratio = statistics.median(w for w, _ in runs["new"]) / statistics.median(
                    w for w, _ in runs["base"]
                )
                print(f"  new / base wall: {ratio:.2f}")


if __name__ == "__main__":
    main()
