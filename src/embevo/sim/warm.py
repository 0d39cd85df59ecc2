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
    warms), and of ``avoid`` in a world with objects, alone and in a shared arena, on the
    task's arena and robot; returns the CPU seconds."""
    import time

    import numpy as np

    from embevo.sim import BatchWorld, get_robot, load_arena
    from embevo.sim.tasks import DEFAULT_TASK, Avoid, EnergyModel, get_task, list_tasks

    class AvoidWithEnergy(Avoid):
        """The paper's reward in a world with objects (a user's task built on `avoid`)."""

        energy = EnergyModel(initial=1.0, maximum=1.0, cost_step=0.0, cost_speed=0.0)

    cpu = time.process_time()
    for task in [get_task(name) for name in list_tasks() if name != DEFAULT_TASK] + [
        AvoidWithEnergy()
    ]:
        arena, robot = load_arena(task.arena), get_robot(task.robot)
        for n, shared in ((1, False), (2, True)):
            world = BatchWorld(arena, robot, n, shared=shared, task=task)
            world.reset(arena.poses[:n])
            world.run_slot(np.zeros((n, robot.n_genes)), 1, 1)
    return time.process_time() - cpu


def main(argv: list[str] | None = None) -> int:
    """Warm the cache; print what it cost and whether the kernels were already there.
    ``--no-tasks``: the distance-only simulator's kernels alone (the tasks' take some 50 s of CPU to compile)."""
    argv = sys.argv[1:] if argv is None else argv
    if any(a != "--no-tasks" for a in argv):
        print(
            f"embevo.sim.warm: unknown option {argv}; expected nothing or --no-tasks",
            file=sys.stderr,
        )
        return 2
    from embevo.sim.bench import first_calls

    calls = first_calls()
    how = "were already cached" if calls["from_cache"] else "compiled and cached"
    print(
        f"embevo: simulator kernels {how} ({calls['first_call_s']:.1f} s,"
        f" {calls['first_call_cpu_s']:.1f} s CPU)"
    )
    if "--no-tasks" not in argv:
        print(f"embevo: the tasks' kernels ready ({warm_tasks():.1f} s CPU)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
