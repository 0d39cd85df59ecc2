"""Compile the simulator's kernels into numba's disk cache now, not at a first run.

``make venv`` (hence ``make reproduce`` and ``make test``) runs ``python -m embevo.sim.warm``
right after installing, so that the first ``embevo reproduce`` of a fresh clone loads its
kernels from the cache (well under a second) instead of compiling them (several seconds).
It calls, on tiny worlds, every path of the shipped code once: for the paper's default
world and for each built-in task's (on the task's arena and robot, and ``avoid`` in a
world with objects), a slot alone (with and without a trajectory; on threads it is the
same kernel), a slot in a shared arena, the step path, a vector env's reset of some robots
and the controllers' step-by-step outputs; and the slot path of the Elman network and the MLP at their default
sizes. Other controller sizes, and a user's own tasks and fitnesses, are compiled by the run
that uses them, as before.

The paths come as :data:`JOBS` of disjoint kernels (a job's kernels are its own, apart from
a world's reset that every job of the same kind of world calls). Where two cores are free,
two processes take the jobs in turn and compile at once: each entry kernel is compiled once
(by the first process that needs it, under its compile lock, `embevo.sim.world.first_call`);
a small helper kernel that two jobs' kernels call (the slot's set-up, the contact test) may
be compiled by both, as part of their callers.
"""

from __future__ import annotations

import sys
import time
from typing import Any

from embevo.machine import usable_cpus

# (world, path): world None is the default (the paper's avoid in the maze, a perceptron),
# "energy" the paper's avoid in a world with objects, "elman" and "mlp" the default world
# with that built-in controller (its default size, the paper's fitness: their slot path
# only), else a built-in task's name. Ordered so that the two processes end about together,
# and that the first two begin with different worlds' reset kernels.
PATHS = ("slot", "step", "shared")
JOBS: tuple[tuple[str | None, str], ...] = tuple(
    (world, path) for path in PATHS for world in (None, "forage", "phototaxis", "explore", "energy")
) + (("elman", "slot"), ("mlp", "slot"))
CONTROLLERS = ("elman", "mlp")


def _task(name: str | None) -> Any:
    """The task object of a job's task name."""
    from embevo.sim.tasks import DEFAULT_TASK, Avoid, EnergyModel, get_task

    if name != "energy":
        return get_task(DEFAULT_TASK if name is None or name in CONTROLLERS else name)

    class AvoidWithEnergy(Avoid):
        """The paper's reward in a world with objects (a user's task built on `avoid`)."""

        energy = EnergyModel(initial=1.0, maximum=1.0, cost_step=0.0, cost_speed=0.0)

    return AvoidWithEnergy()


def run_job(task_name: str | None, path: str) -> tuple[float, int]:
    """Call one job's kernels; returns (its CPU seconds, how many functions numba compiled)."""
    import numpy as np
    from numba.core import event

    from embevo.sim import BatchWorld, get_robot, load_arena

    class Count(event.Listener):
        compiled = 0

        def on_start(self, event: Any) -> None:
            pass

        def on_end(self, event: Any) -> None:
            Count.compiled += 1

    cpu = time.process_time()
    task = _task(task_name)
    arena, robot = load_arena(task.arena), get_robot(task.robot)
    with event.install_listener("numba:compile", Count()):
        n = 2 if path == "shared" else 1
        controller = task_name if task_name in CONTROLLERS else "perceptron"
        world = BatchWorld(
            arena, robot, n, shared=path == "shared", task=task, controller=controller
        )
        world.reset(arena.poses[:n])
        genomes = np.zeros((n, world.n_genes))
        if path == "step":
            world.step(np.zeros((n, 2)))
        else:
            world.run_slot(genomes, 1, 1)
            world.run_slot(genomes, 1, 1, trajectory=True)
        if path == "slot" and controller == "perceptron":
            world.reset_robots([0], world.poses[:1])  # a vector env's autoreset of some
            world.controller_outputs(genomes)
            if task_name is None:
                world.perceptron_outputs(genomes)
    return time.process_time() - cpu, Count.compiled


def warm(jobs: tuple[tuple[str | None, str], ...] = JOBS, processes: int | None = None) -> dict:
    """Run ``jobs`` (in ``processes`` processes, default two where this process may use two
    CPUs, else one), printing each as it ends; returns the wall and CPU seconds (the jobs'
    own) and the functions compiled."""
    processes = min(2, usable_cpus()) if processes is None else processes
    start = time.perf_counter()
    total = {"cpu_s": 0.0, "compiled": 0}

    def done(job: tuple[str | None, str], cpu: float, compiled: int) -> None:
        total["cpu_s"] += cpu
        total["compiled"] += compiled
        what = f"{compiled} functions compiled" if compiled else "from the cache"
        name = job[0] or "default"
        print(f"embevo: warmed {name} {job[1]} ({what}, {cpu:.1f} s CPU)", flush=True)

    if processes <= 1 or len(jobs) <= 1:
        for job in jobs:
            done(job, *run_job(*job))
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(processes, mp_context=context) as pool:
            futures = {pool.submit(run_job, *job): job for job in jobs}
            for future in as_completed(futures):
                done(futures[future], *future.result())
    return {"wall_s": time.perf_counter() - start, **total}


def main(argv: list[str] | None = None) -> int:
    """Warm the cache; print what it cost and whether the kernels were already there.
    ``--no-tasks``: the default world's kernels alone (the tasks' take some 80 s of CPU to
    compile); ``--processes N``: how many processes (default: two where two cores are free)."""
    argv = sys.argv[1:] if argv is None else argv
    jobs, processes, rest = JOBS, None, list(argv)
    while rest:
        option = rest.pop(0)
        if option == "--no-tasks":
            jobs = tuple(job for job in JOBS if job[0] is None)
        elif option == "--processes":
            value = rest.pop(0) if rest else None
            if value is None or not value.isdigit() or int(value) < 1:
                print(
                    f"embevo.sim.warm: --processes: expected a whole number >= 1, got {value!r}",
                    file=sys.stderr,
                )
                return 2
            processes = int(value)
        else:
            print(
                f"embevo.sim.warm: unknown option {option!r};"
                " expected --no-tasks and/or --processes N",
                file=sys.stderr,
            )
            return 2
    result = warm(jobs, processes)
    how = "compiled and cached" if result["compiled"] else "were already cached"
    print(
        f"embevo: simulator kernels {how} ({result['wall_s']:.1f} s, {result['cpu_s']:.1f} s CPU)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
