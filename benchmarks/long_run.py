"""Long runs: wall time, CPU time per slot, database bytes per slot and peak memory of `embevo run` by length.

The paper's protocol (`examples/paper.toml`) with one run per algorithm (two runs in all,
or two swarms of `--robots N` robots sharing an arena), at 1,000, 10,000 and 100,000
slots per run, one process. A run's cost per slot should stay flat as it grows (its
chunks write only what changed and its algorithms stay in memory).

    .venv/bin/python benchmarks/long_run.py [--slots 2000 10000 100000] [--repeat 1]
        [--jobs 1] [--robots 1] [--report] [--in-process [--runs 1]] [--keep DIR]

Each row is one length: the median over `--repeat` runs of the wall time, the CPU time
(of the `embevo run` process and its workers: the fairer measure on a shared machine),
the CPU time per robot-slot, the same net of the start-up (imports, loading the compiled
simulator: measured by a run of one slot, after a first one that may compile it, and
subtracted), its ratio to the first length's, the database size and bytes per
robot-slot, and the run's peak resident memory. `--report` also times `embevo validate --top 100` and `embevo report` on the
longest run's database (wall, CPU, peak memory). `--in-process` instead runs each length
in this process and prints its CPU time per robot-slot from the end of its
first chunk on (free of the start-up, which weighs most on the shortest run), its ratio
to the first length's, and the same in each tenth of the run (a ratio within one run), and
where that CPU time went, from a second run of the same length with each call timed (the
timing's own cost, some 4 us a slot, is left out of the first run's figure): the simulator (`run_slot`: the kernel and its call), the
algorithms (the core's and the compiled twin's ask and tell), the database
(`Store.save_progress`) and the rest (the batch's loop, a chunk's end); and its cost per robot-step against the kernel's, measured around it in this process
(one thread, 1024 robots of the same arena and robot, slots of the same length: the median
of five slots before the run and five after). The load
average is printed with the numbers: the machine may be shared.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
CLI = [sys.executable, "-m", "embevo.cli.main"]
STEPS_PER_SLOT = 120  # examples/paper.toml: recovery 60 + evaluation 60


def database_bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.glob("results.sqlite*"))


def measured(command: list[str]) -> tuple[float, float, float]:
    """(wall seconds, CPU seconds, peak resident MB) of one command and its children."""
    start = time.perf_counter()
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(process.pid, 0)
    wall = time.perf_counter() - start
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode != 0:
        raise SystemExit(f"{' '.join(command)}: exit status {process.returncode}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024


def run_command(slots: int, jobs: int, robots: int, out: Path) -> list[str]:
    return [
        *CLI, "run", str(ROOT / "examples" / "paper.toml"), "--set", "runs=1",
        "--set", f"slots={slots}", "--set", f"robots={robots}", "--out", str(out), "--quiet",
        "--jobs", str(jobs),
    ]  # fmt: skip


def load() -> str:
    return "load average " + " ".join(f"{x:.1f}" for x in os.getloadavg())


def in_process(
    slots: int, robots: int, out: Path, runs: int = 1, *, shares: bool = False
) -> tuple[float, list[float], dict[str, float]]:
    """(CPU microseconds per robot-slot, the same in each tenth of the run, the shares of
    that CPU time) of one run made in this process, from the end of its first chunk on (so
    free of the start-up). The shares only with `shares`: timing each call costs some 4 us
    a slot (two CPU-clock reads a call), so the cost per slot is measured without them."""
    import numpy as np

    from embevo.core.online import OnePlusOneOnline
    from embevo.experiment import batches
    from embevo.experiment.config import load_config
    from embevo.experiment.runner import execute, new_experiment
    from embevo.experiment.store import Store

    sets = [f"runs={runs}", f"slots={slots}", f"robots={robots}"]
    config = load_config(str(ROOT / "examples" / "paper.toml"), sets)
    marks: list[tuple[int, float]] = []  # (robot-slots done, CPU seconds) after each chunk
    spent = {"simulator": 0.0, "algorithms": 0.0, "database": 0.0}

    def progress(done: int, total: int, finished: int) -> None:
        marks.append((done, time.process_time()))

    def timed(name: str, function: Any) -> Any:
        def call(*args: Any, **kwargs: Any) -> Any:
            start = time.process_time()
            try:
                return function(*args, **kwargs)
            finally:
                if marks:  # from the end of the first chunk on
                    spent[name] += time.process_time() - start

        return call

    run_slot = timed("simulator", batches.run_slot)
    patches: list[tuple[Any, str, Any]] = [
        (batches, "run_slot", run_slot),
        (Store, "save_progress", timed("database", Store.save_progress)),
    ]
    owners: list[Any] = [OnePlusOneOnline]  # the core's ask and tell, and the twin's
    try:
        from embevo.experiment.compiled_core import CompiledAlgorithms

        owners.append(CompiledAlgorithms)
    except ImportError:  # a tree without the twin: the core alone
        pass
    for owner in owners:
        for name in ("ask", "tell"):
            patches.append((owner, name, timed("algorithms", getattr(owner, name))))
    if not shares:
        patches = []
    saved = [(owner, name, getattr(owner, name)) for owner, name, _ in patches]
    for owner, name, value in patches:
        setattr(owner, name, value)
    try:
        with new_experiment(out, config) as store:
            execute(store, progress=progress)
    finally:
        for owner, name, value in saved:
            setattr(owner, name, value)
    done, cpu = np.array(marks, dtype=float).T
    edges = np.linspace(done[0], done[-1], 11)
    per_tenth = 1e6 * np.diff(np.interp(edges, done, cpu)) / np.diff(edges)
    total = cpu[-1] - cpu[0]
    parts = {name: value / total for name, value in spent.items()} if shares else {}
    if shares:
        parts["rest"] = 1.0 - sum(parts.values())
    per_slot = 1e6 * total / (done[-1] - done[0])
    return per_slot, per_tenth.tolist(), parts


def kernel_ns(robots: int = 1024, slots: int = 5) -> list[float]:
    """CPU nanoseconds per robot-step of the paper's slot (recovery and evaluation) for
    `robots` robots of its arena and robot on one thread, random genomes: the kernel's cost
    in each of `slots` slots."""
    import numpy as np

    from embevo.sim import BatchWorld

    world = BatchWorld("maze", "paper-sim", robots, parallel=False)
    rng = np.random.default_rng(0)
    radius = world.robot.radius
    world.reset(np.array([world.arena.random_free_pose(rng, radius) for _ in range(robots)]))
    genomes = rng.uniform(-4.0, 4.0, (robots, world.n_genes))
    world.run_slot(genomes, 60, 60)  # a first call (compiled code loaded)
    costs = []
    for _ in range(slots):
        start = time.process_time()
        world.run_slot(genomes, 60, 60)
        costs.append(time.process_time() - start)
    return [1e9 * cost / (robots * STEPS_PER_SLOT) for cost in costs]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slots", type=int, nargs="+", default=[1000, 10000, 100000])
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--robots", type=int, default=1)
    parser.add_argument("--runs", type=int, default=1, help="runs per algorithm (--in-process)")
    parser.add_argument("--report", action="store_true")
    parser.add_argument("--in-process", action="store_true")
    parser.add_argument("--keep", type=Path, help="keep the databases in this folder")
    args = parser.parse_args()
    robot_runs = 2 * args.robots * (args.runs if args.in_process else 1)  # both algorithms
    runs = args.runs if args.in_process else 1
    swarm = f"{2 * runs} swarms of {args.robots} robots" if args.robots > 1 else f"{2 * runs} runs"
    print(
        f"{os.cpu_count()} cores; examples/paper.toml, runs={runs} ({swarm}), --jobs {args.jobs};"
        f" {load()}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        base = args.keep or Path(tmp)
        base.mkdir(parents=True, exist_ok=True)
        if args.in_process:
            here(args, base, robot_runs)
        else:
            by_command(args, base, robot_runs)


def by_command(args: argparse.Namespace, base: Path, robot_runs: int) -> None:
    """The table of `embevo run` commands, one per length (and `--report`'s timings)."""
    # twice: the first may compile the simulator (a cold cache), which runs never pay
    measured(run_command(1, args.jobs, args.robots, base / "warm"))
    _, startup, _ = measured(run_command(1, args.jobs, args.robots, base / "startup"))
    print(f"start-up (a run of one slot): {startup:.2f} s of CPU")
    print(
        f"{'slots/run':>10} {'wall s':>8} {'CPU s':>8} {'CPU us/slot':>12} {'net us/slot':>12}"
        f" {'net ratio':>10} {'DB MB':>8} {'DB B/slot':>10} {'peak MB':>8}  load"
    )
    longest, first_net = None, None
    for slots in args.slots:
        walls, cpus, sizes, peaks = [], [], [], []
        for k in range(args.repeat):
            out = base / f"run-{slots}-{k}"
            wall, cpu, peak = measured(run_command(slots, args.jobs, args.robots, out))
            walls.append(wall)
            cpus.append(cpu)
            sizes.append(database_bytes(out))
            peaks.append(peak)
            longest = out
        wall, cpu = statistics.median(walls), statistics.median(cpus)
        size, peak = statistics.median(sizes), max(peaks)
        total = robot_runs * slots  # robot-slots of the experiment
        net = 1e6 * (cpu - startup) / total
        first_net = first_net or net
        print(
            f"{slots:>10,} {wall:>8.2f} {cpu:>8.2f} {1e6 * cpu / total:>12.1f} {net:>12.1f}"
            f" {net / first_net:>10.2f} {size / 1e6:>8.2f} {size / total:>10.1f}"
            f" {peak:>8.0f}  {load()}"
        )
    if args.report and longest is not None:
        for name, extra in (("validate --top 100", ["--top", "100"]), ("report", [])):
            command = [*CLI, name.split()[0], str(longest), *extra, "--quiet"]
            wall, cpu, peak = measured(command)
            print(
                f"{name} on the longest run: {wall:.1f} s wall, {cpu:.1f} s CPU,"
                f" peak {peak:.0f} MB; {load()}"
            )


def here(args: argparse.Namespace, base: Path, robot_runs: int) -> None:
    """Each length run in this process: CPU per slot from its first chunk's end, by tenth,
    and its shares."""
    print("in this process, from the end of each run's first chunk:")
    first = None
    for slots in args.slots:
        out = base / f"here-{slots}"
        before = kernel_ns()  # the kernel measured before and after the run (the machine's
        # speed moves): the median of both
        per_slot, tenths, _ = in_process(slots, args.robots, out, args.runs)
        timed, _, shares = in_process(
            slots, args.robots, base / f"timed-{slots}", args.runs, shares=True
        )
        first = first or per_slot
        size = database_bytes(out) / (robot_runs * slots)
        print(
            f"{slots:>10,} slots/run: CPU {per_slot:.1f} us/slot ({per_slot / first:.2f} x the"
            f" first length's), DB {size:.0f} B/slot; by tenth"
            f" {' '.join(f'{x:.0f}' for x in tenths)} (last/first {tenths[-1] / tenths[0]:.2f});"
            f" {load()}"
        )
        step = 1e3 * per_slot / STEPS_PER_SLOT
        kernel = statistics.median(before + kernel_ns())
        print(
            f"{'':>10}  per robot-step: {step:.0f} ns all in, the kernel {kernel:.0f} ns (1024"
            f" robots, one thread): {step / kernel:.2f} x; shares (of a second run, each call"
            f" timed: {timed:.1f} us/slot): "
            + ", ".join(f"{name} {100 * value:.0f}%" for name, value in shares.items())
        )


if __name__ == "__main__":
    main()
