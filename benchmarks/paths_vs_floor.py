"""Each one-thread path of the simulator against the floor of a robot-step, in CPU time.

    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/paths_vs_floor.py --sizes 1,1024 --repeats 7

``embevo bench`` prints the same ratios in wall-clock time; on a machine that other work
keeps busy, CPU time (the process's, which a wait for a core does not inflate) compares
them better. For each size: the slot path on one thread (``run_slot``, 60 + 60 steps), the
step path (``step`` with a numpy perceptron, as in ``embevo bench``) and the floor
(``embevo.sim.floor.scalar_floor`` at the poses of a real slot) and the chained floor (the
same work, each step waiting for the one before, as a robot's do), interleaved, medians of
``--repeats`` rounds; the load average is printed with them.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np

from embevo.sim import get_robot, load_arena
from embevo.sim.bench import _free_poses, floor_inputs, step_path
from embevo.sim.floor import scalar_floor
from embevo.sim.world import BatchWorld


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="1,1024")
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    maze, robot = load_arena("maze"), get_robot("paper-sim")
    inputs = floor_inputs()
    runs: dict[str, tuple[Callable[[], object], int]] = {
        "floor": (lambda: scalar_floor(**inputs), len(inputs["poses"])),
        "chained": (lambda: scalar_floor(**inputs, chained=True), len(inputs["poses"])),
    }
    for n in (int(x) for x in args.sizes.split(",")):
        rng = np.random.default_rng(n)
        genomes = rng.uniform(-4, 4, (n, robot.n_genes))
        slot_world = BatchWorld(maze, robot, n, parallel=False)
        slot_world.reset(_free_poses(maze, robot.radius, n, rng))
        step_world = BatchWorld(maze, robot, n, parallel=False)
        step_world.reset(slot_world.poses)
        calls = max(1, 4000 // n)

        def slot(w: BatchWorld = slot_world, g: np.ndarray = genomes, k: int = calls) -> None:
            for _ in range(k):
                w.run_slot(g, 60, 60)

        runs[f"slot.{n}"] = (slot, calls * n * 120)
        runs[f"step.{n}"] = (step_path(step_world, genomes, 120), n * 120)
    for run, _ in runs.values():
        run()  # compile or load
    times: dict[str, list[float]] = {key: [] for key in runs}
    load = os.getloadavg()[0]
    for _ in range(max(1, args.repeats)):
        for key, (run, robot_steps) in runs.items():
            start = time.process_time()
            run()
            times[key].append((time.process_time() - start) / robot_steps * 1e9)
    ns = {key: float(np.median(value)) for key, value in times.items()}
    print(
        f"CPU ns per robot-step, one thread, median of {args.repeats} interleaved rounds;"
        f" cores {os.cpu_count()}, load average {load:.1f} -> {os.getloadavg()[0]:.1f}"
    )
    for key, value in ns.items():
        print(f"  {key:10s} {value:8.1f} ns  {value / ns['floor']:5.2f}x the floor")


if __name__ == "__main__":
    main()
