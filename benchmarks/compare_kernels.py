"""Old kernels against new: same results (bit for bit) and time, interleaved.

The simulator (``embevo/sim/kernels.py`` and ``world.py``) of a git revision is copied into a
temporary folder and imported beside the working tree's: the check runs both in one process;
the timings alternate old and new processes on a shared machine, so their times compare as
ratios.

    .venv/bin/python benchmarks/compare_kernels.py --base 0ed3269            # check + time
    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/compare_kernels.py --only time

``check``: every scenario (independent robots on one thread and on threads, every robot
preset, noise, trajectories, the step path, swarms with and without the cell list) must give
identical fitness, poses, readings, speeds and rewards (swarms also of 300 and 2000 robots in
copies of the field, where the walls' grid reaches its cell cap). ``time``: ns per robot-step of each
path, median and minimum of ``--repeats`` alternating runs (each a fresh process of one side,
kernels from the cache), with the load average. Times are
the process's CPU time (all its threads), not the wall clock: on a machine busy with other
work a run that waits for a core is not charged for the wait.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parent.parent


def import_old(base: str, folder: Path) -> Any:
    """The BatchWorld class of revision ``base``, importable beside the current one."""
    for name in ("kernels", "world"):
        text = subprocess.run(
            ["git", "-C", str(REPO), "show", f"{base}:src/embevo/sim/{name}.py"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        text = text.replace("from embevo.sim import kernels as K", "import old_kernels as K")
        path = folder / f"old_{name}.py"
        if not path.exists() or path.read_text() != text:  # unchanged: its numba cache holds
            path.write_text(text)
    sys.path.insert(0, str(folder))
    old_world = importlib.import_module("old_world")
    old_kernels = importlib.import_module("old_kernels")
    if hasattr(old_world, "drivers_for"):  # else the old world would run today's drivers
        new_drivers_for = old_world.drivers_for

        def drivers_for(spec: np.ndarray, *args: Any, objects: bool = False, **kw: Any) -> Any:
            if len(args) > 2:  # (fitness, reward, objects)
                *args, objects = args
            drivers = new_drivers_for(spec, *args, objects=objects, **kw)
            if drivers is not new_drivers_for(spec, objects=objects):
                raise SystemExit("compare_kernels: only the default controller and fitness")
            return old_kernels.OBJECT_DRIVERS if objects else old_kernels.DEFAULT_DRIVERS

        old_world.drivers_for = drivers_for
    return old_world.BatchWorld


def _slots(world: Any, genomes: np.ndarray, slots: int) -> list[np.ndarray]:
    out = []
    for k in range(slots):
        fit, traj = world.run_slot(genomes, 20 + k, 40, trajectory=True)
        out += [fit, traj, world.readings]
    return out


def scenarios(world_class: Any) -> dict[str, list[np.ndarray]]:
    """Every path, every robot preset, noise, swarms: the arrays each produces."""
    from embevo.sim import free_start_poses, get_robot, load_arena
    from embevo.sim.bench import swarm_arena

    results: dict[str, list[np.ndarray]] = {}
    maze, field, labyrinth = load_arena("maze"), load_arena("field"), load_arena("labyrinth")
    for robot_name, arena in (
        ("paper-sim", maze),
        ("bioloid", field),
        ("epuck", labyrinth),
        ("thymio", maze),
    ):
        robot = get_robot(robot_name)
        rng = np.random.default_rng(len(robot_name))
        n = 14
        poses = np.array([arena.random_free_pose(rng, robot.radius) for _ in range(n)])
        genomes = rng.uniform(-4, 4, (n, robot.n_genes))
        for parallel in (False, True):
            world = world_class(
                arena, robot, n, sensor_noise=0.05, motor_noise=0.1, parallel=parallel,
                noise_seeds=list(range(n)),
            )  # fmt: skip
            world.reset(poses)
            results[f"{robot_name}-parallel={parallel}"] = _slots(world, genomes, 3)
        world = world_class(arena, robot, n, motor_noise=0.05)
        world.reset(poses)
        steps = []
        for _ in range(60):
            steps += list(world.step(rng.uniform(-1.2, 1.2, (n, 2))))
        results[f"{robot_name}-step"] = steps
    robot = get_robot("paper-sim")
    # (robots, arena, slots, steps): the field below and above the cell-list threshold;
    # tiled fields whose walls' grid is in full, then capped (wider cells)
    swarms = (
        (10, field, 3, 40),
        (60, field, 3, 40),
        (300, swarm_arena(300), 2, 10),
        (2000, swarm_arena(2000), 2, 10),
    )
    for n, arena, slots, n_steps in swarms:
        rng = np.random.default_rng(n)
        poses = free_start_poses(arena, n, rng, robot.radius, 2.5 * robot.radius)
        genomes = rng.uniform(-4, 4, (n, robot.n_genes))
        world = world_class(arena, robot, n, shared=True, sensor_noise=0.02, motor_noise=0.05)
        results[f"swarm-{n}-reset"] = [world.reset(poses)]
        results[f"swarm-{n}"] = _slots(world, genomes, slots)
        steps = []
        for _ in range(n_steps):
            steps += list(world.step(rng.uniform(-1, 1, (n, 2))))
        results[f"swarm-{n}-step"] = steps
    dense = load_arena("open")  # crowded: many contacts between robots
    rng = np.random.default_rng(5)
    poses = free_start_poses(dense, 120, rng, robot.radius)
    world = world_class(dense, robot, 120, shared=True)
    world.reset(poses)
    results["crowd-120"] = _slots(world, rng.uniform(-4, 4, (120, robot.n_genes)), 2)
    return results


def check(old: Any, new: Any) -> bool:
    """True when every scenario gives identical arrays under both simulators."""
    a, b = scenarios(old), scenarios(new)
    same = True
    for key in a:
        equal = all(np.array_equal(x, y) for x, y in zip(a[key], b[key], strict=True))
        worst = max(
            float(np.max(np.abs(x - y), initial=0.0)) for x, y in zip(a[key], b[key], strict=True)
        )
        print(f"  {key:28s} {'identical' if equal else f'DIFFERENT (max abs {worst:.3g})'}")
        same &= equal
    return same


def _timed(make: Callable[[], Callable[[], int]]) -> Callable[[], float]:
    run = make()
    run()  # compile or load

    def once() -> float:
        start = time.process_time()  # CPU time: what the work costs, not how long it waited
        robot_steps = run()
        return (time.process_time() - start) * 1e9 / robot_steps

    return once


def cases(world_class: Any, sizes: list[int], swarm_sizes: list[int]) -> dict[str, Any]:
    """The timed paths: ``name -> a function returning ns per robot-step of one run``."""
    from embevo.sim import free_start_poses, get_robot, load_arena
    from embevo.sim.bench import swarm_arena

    maze, robot = load_arena("maze"), get_robot("paper-sim")
    out = {}
    for n in sizes:
        rng = np.random.default_rng(n)
        poses = np.array([maze.random_free_pose(rng, robot.radius) for _ in range(n)])
        genomes = rng.uniform(-4, 4, (n, robot.n_genes))
        for label, parallel in (("serial", False), ("threads", True)):

            def make(
                parallel: bool = parallel, n: int = n, g: np.ndarray = genomes, p: Any = poses
            ) -> Any:
                world = world_class(maze, robot, n, parallel=parallel)
                world.reset(p)
                return lambda: (world.run_slot(g, 60, 60), n * 120)[1]

            out[f"{label}.{n}"] = _timed(make)

        def make_step(n: int = n, p: Any = poses) -> Any:
            world = world_class(maze, robot, n)
            world.reset(p)
            outputs = np.random.default_rng(0).uniform(-1, 1, (n, 2))
            return lambda: ([world.step(outputs) for _ in range(20)], n * 20)[1]

        out[f"step.{n}"] = _timed(make_step)
    for n in swarm_sizes:
        arena = swarm_arena(n)
        rng = np.random.default_rng(n)
        poses = free_start_poses(arena, n, rng, robot.radius, 2.5 * robot.radius)
        genomes = rng.uniform(-4, 4, (n, robot.n_genes))

        def make_swarm(n: int = n, a: Any = arena, p: Any = poses, g: Any = genomes) -> Any:
            world = world_class(a, robot, n, shared=True)
            world.reset(p)
            return lambda: (world.run_slot(g, 30, 30), n * 60)[1]

        out[f"swarm.{n}"] = _timed(make_swarm)
    return out


def time_once(side: str, base: str, folder: Path, args: argparse.Namespace) -> dict[str, float]:
    """One timing of every case of one side, in this process alone (see `compare_times`)."""
    if side == "old":
        world_class = import_old(base, folder)
    else:
        from embevo.sim.world import BatchWorld as world_class
    return {key: once() for key, once in cases(world_class, args.sizes, args.swarm_sizes).items()}


def compare_times(base: str, folder: Path, args: argparse.Namespace) -> None:
    """Old and new alternately, ``repeats`` times, each timing in a fresh process of its own;
    medians, minima and their ratio.

    Why not both in one process: numba's dispatchers recognise a named tuple by its fields'
    types, not by its class, so the old and the new ``State`` (same fields) confuse each
    other's dispatch, which then costs up to a millisecond per call (the results stay right:
    ``check`` runs both in one process)."""
    command = [sys.executable, __file__, "--base", base, "--folder", str(folder)]
    command += ["--sizes", ",".join(map(str, args.sizes))]
    command += ["--swarm-sizes", ",".join(map(str, args.swarm_sizes))]
    times: dict[str, dict[str, list[float]]] = {}
    loads = [os.getloadavg()[0]]
    for _ in range(args.repeats):
        for side in ("old", "new"):
            out = subprocess.run(
                [*command, "--time-one", side], check=True, capture_output=True, text=True
            ).stdout
            for key, value in json.loads(out.strip().splitlines()[-1]).items():
                times.setdefault(key, {"old": [], "new": []})[side].append(value)
        loads.append(os.getloadavg()[0])
    threads = os.environ.get("NUMBA_NUM_THREADS", "default")
    print(
        f"CPU ns per robot-step, {args.repeats} alternating repeats, NUMBA_NUM_THREADS={threads},"
        f" {os.cpu_count()} CPUs, load average {min(loads):.1f}-{max(loads):.1f}"
    )
    print(
        f"{'path':>14} {'old median':>11} {'new median':>11} {'old min':>8} {'new min':>8} {'old/new':>8}"
    )
    for key, t in times.items():
        om, nm = float(np.median(t["old"])), float(np.median(t["new"]))
        print(
            f"{key:>14} {om:>11.0f} {nm:>11.0f} {min(t['old']):>8.0f} {min(t['new']):>8.0f}"
            f" {om / nm:>8.2f}"
        )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default="df53bb5", help="the old revision (git)")
    parser.add_argument("--only", choices=("check", "time"), default=None)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--sizes", type=lambda t: [int(x) for x in t.split(",")], default=[1, 256])
    parser.add_argument(
        "--swarm-sizes", type=lambda t: [int(x) for x in t.split(",")], default=[64, 1024]
    )
    parser.add_argument("--time-one", choices=("old", "new"), help=argparse.SUPPRESS)
    parser.add_argument("--folder", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.time_one:
        print(json.dumps(time_once(args.time_one, args.base, args.folder, args)))
        return 0
    with tempfile.TemporaryDirectory() as folder:
        ok = True
        if args.only in (None, "check"):
            from embevo.sim.world import BatchWorld

            print(f"same results as {args.base}?")
            ok = check(import_old(args.base, Path(folder)), BatchWorld)
        if args.only in (None, "time"):
            compare_times(args.base, Path(folder), args)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
