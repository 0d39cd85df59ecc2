"""Compile the simulator's kernels into numba's disk cache now, not at a first run.

``make venv`` (hence ``make reproduce`` and ``make test``) runs ``python -m embevo.sim.warm``
right after installing, so that the first ``embevo reproduce`` of a fresh clone loads its
kernels from the cache (well under a second) instead of compiling them (several seconds).
It calls every default path once (reset, a slot on one thread and on threads, with and
without a trajectory, a shared arena, the step path) on a tiny world, then each built-in
task's slot paths on its own arena and robot (`warm_tasks`); controllers and fitnesses other
than the defaults are compiled by the run that uses them, as before.
"""

from __future__ import annotations

import sys


def warm_tasks() -> float:
    """One slot of each built-in task other than ``avoid`` (whose kernels `first_calls`
    warms), alone and in a shared arena, on its arena and robot; returns the CPU seconds."""
    import time

    import numpy as np

    from embevo.sim import BatchWorld, get_robot, load_arena
    from embevo.sim.tasks import get_task, list_tasks

    cpu = time.process_time()
    for name in list_tasks():
        task = get_task(name)
        if name == "avoid":
            continue
        arena, robot = load_arena(task.arena), get_robot(task.robot)
        for n, shared in ((1, False), (2, True)):
            world = BatchWorld(arena, robot, n, shared=shared, task=name)
            world.reset(arena.poses[:n])
            world.run_slot(np.zeros((n, robot.n_genes)), 1, 1)
    return time.process_time() - cpu


def main() -> int:
    """Warm the cache; print what it cost and whether the kernels were already there."""
    from embevo.sim.bench import first_calls

    calls = first_calls()
    how = "were already cached" if calls["from_cache"] else "compiled and cached"
    print(
        f"embevo: simulator kernels {how} ({calls['first_call_s']:.1f} s,"
        f" {calls['first_call_cpu_s']:.1f} s CPU)"
    )
    print(f"embevo: the tasks' kernels ready ({warm_tasks():.1f} s CPU)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
