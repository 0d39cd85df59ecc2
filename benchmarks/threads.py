"""One thread against the thread pool for slots of independent robots, and the default choice.

    .venv/bin/python benchmarks/threads.py --sizes 8,16,32,64,256,1024 --steps 120

For each size, three worlds on the same poses and genomes (``parallel=False``, ``True`` and
the default ``None``, which picks by the slot's size: ``world.THREADS_MIN_WORK``) run slots
in turn; each figure is the median over ``--repeats`` rounds of the wall-clock ns per
robot-step (the threads' gain is in wall-clock time), so that the ratios compare runs made
in the same conditions. The load average and the core count are printed with them: on a
machine whose other core is busy the threads gain less (a fair scheduler still gives two
threads more of the machine than one).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from embevo.sim import get_robot, load_arena
from embevo.sim.bench import _free_poses
from embevo.sim.world import THREADS_MIN_WORK, BatchWorld, thread_count


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="8,16,32,64,256,1024")
    parser.add_argument("--steps", type=int, default=120, help="steps per slot")
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    maze, robot = load_arena("maze"), get_robot("paper-sim")
    steps = args.steps
    print(
        f"cores {os.cpu_count()}, threads {thread_count()}, load average"
        f" {os.getloadavg()[0]:.1f}, {steps} steps a slot, THREADS_MIN_WORK {THREADS_MIN_WORK}"
    )
    print(f"{'robots':>7} {'one thread':>11} {'threads':>8} {'default':>8} {'gain':>6}  default")
    for n in (int(x) for x in args.sizes.split(",")):
        rng = np.random.default_rng(n)
        poses = _free_poses(maze, robot.radius, n, rng)
        genomes = rng.uniform(-4, 4, (n, robot.n_genes))
        worlds = {p: BatchWorld(maze, robot, n, parallel=p) for p in (False, True, None)}
        for world in worlds.values():
            world.reset(poses)
            world.run_slot(genomes, 1, 1)  # compile or load
        calls = max(1, 200_000 // (n * steps))
        times: dict[bool | None, list[float]] = {p: [] for p in worlds}
        for _ in range(max(1, args.repeats)):
            for p, world in worlds.items():
                start = time.perf_counter()
                for _ in range(calls):
                    world.run_slot(genomes, steps // 2, steps - steps // 2)
                times[p].append((time.perf_counter() - start) / (calls * n * steps) * 1e9)
        ns = {p: float(np.median(t)) for p, t in times.items()}
        choice = "threads" if worlds[None]._use_threads(steps) else "one thread"
        print(
            f"{n:>7} {ns[False]:>11.0f} {ns[True]:>8.0f} {ns[None]:>8.0f}"
            f" {ns[False] / ns[True]:>5.2f}x  {choice}"
        )
    print(f"load average after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
