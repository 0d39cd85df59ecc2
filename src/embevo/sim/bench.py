"""The simulator benchmark behind ``embevo bench``: robot-steps per second, slot and step paths.

Each size runs the paper-sim robot, each robot in its own copy of the default maze
(independent runs stepped together), with random genomes in [-4, 4] from random free poses:

* ``slot.N``: :meth:`BatchWorld.run_slot` with 60 recovery + 60 evaluation steps, repeated;
  everything inside compiled code.
* ``step.N``: :meth:`BatchWorld.step` once per step, the perceptron computed with numpy in
  Python (what a user stepping the world by hand does).
* the floor (:func:`floor`): the work a robot-step cannot do without, alone in a bare
  kernel (:mod:`embevo.sim.floor`), one thread; ``vs_floor`` gives each path's ns per
  robot-step as a multiple of it (robots in their own arena copies only).

A figure is the median over the repeats of ``N * steps / seconds`` (each repeat runs at least
``min_time`` seconds).

``shared=True`` (``embevo bench --swarm``) puts all N robots in one arena instead (default the
8 m ``field``, sizes 10 and 50), from non-overlapping random poses, where they see and bump into
each other: the cost of a swarm.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from embevo.sim.arena import DEFAULT_ARENA, Arena, load_arena
from embevo.sim.robot import DEFAULT_ROBOT, get_robot

DEFAULT_SIZES = (1, 100, 1024)
SWARM_SIZES = (10, 50)
SWARM_ARENA = "field"
RECOVERY_STEPS = 60
EVALUATION_STEPS = 60


def first_calls() -> dict[str, Any]:
    """Time the first call of every kernel path in this process (compile or cache load)."""
    from embevo.sim import kernels
    from embevo.sim.world import PARALLEL_MIN_ROBOTS, BatchWorld

    arena = load_arena(DEFAULT_ARENA)
    robot = get_robot(DEFAULT_ROBOT)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    cpu = time.process_time()
    for n, shared in ((1, False), (PARALLEL_MIN_ROBOTS, False), (2, True)):
        world = BatchWorld(arena, robot, n, shared=shared, parallel=not shared and n > 1)
        world.reset(
            arena.poses[:n] if n <= len(arena.poses) else _free_poses(arena, robot.radius, n, rng)
        )
        genomes = rng.uniform(-4, 4, (n, robot.n_genes))
        world.run_slot(genomes, 1, 1)
        world.run_slot(genomes, 1, 1, trajectory=True)
        world.step(world.perceptron_outputs(genomes))
        if not shared:
            world.reset_robots([0], world.poses[:1])  # a vector env's autoreset of some
    seconds = time.perf_counter() - start
    cpu = time.process_time() - cpu
    dispatchers = [
        getattr(kernels, name)
        for name in (
            "step_batch",
            "sense_all",
            "sense_some",
            "slot_independent",
            "slot_shared",
        )
    ]
    hits = sum(sum(d.stats.cache_hits.values()) for d in dispatchers)
    misses = sum(sum(d.stats.cache_misses.values()) for d in dispatchers)
    return {
        "first_call_s": round(seconds, 3),
        "first_call_cpu_s": round(cpu, 3),
        "from_cache": hits > 0 and misses == 0,
    }


def cold_compile() -> dict[str, float]:
    """The first calls in a fresh interpreter with an empty numba cache (true compile time):
    wall-clock and CPU seconds (the CPU time is what a busy machine does not inflate)."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        code = "import json; from embevo.sim.bench import first_calls; print(json.dumps(first_calls()))"
        result = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
    calls = json.loads(result.stdout.strip().splitlines()[-1])
    return {
        "cold_compile_s": calls["first_call_s"],
        "cold_compile_cpu_s": calls["first_call_cpu_s"],
    }


def _free_poses(arena: Arena, radius: float, n: int, rng: np.random.Generator) -> np.ndarray:
    return np.array([arena.random_free_pose(rng, radius) for _ in range(n)])


def timed_calls(
    run: Callable[[], Any], min_time: float, clock: Callable[[], float] = time.perf_counter
) -> tuple[int, float]:
    """Call ``run()`` until ``min_time`` seconds of ``clock`` have passed: (calls, seconds)."""
    calls = 0
    start = clock()
    while True:
        run()
        calls += 1
        elapsed = clock() - start
        if elapsed >= min_time:
            return calls, elapsed


def _rate(run: Any, robot_steps: int, min_time: float, repeats: int) -> float:
    rates = []
    for _ in range(max(1, repeats)):
        calls, elapsed = timed_calls(run, min_time)
        rates.append(calls * robot_steps / elapsed)
    return float(np.median(rates))


def _refill(world: Any) -> Callable[[], None]:
    """What starts each timed run of ``world`` with every robot's energy full (nothing
    without an energy model), so that none runs out (and stops) as the runs go on: the
    figure is that of robots that move."""
    if world.energy_model is None:
        return lambda: None
    full = np.full(world.n_robots, world.energy_model.maximum)

    def refill() -> None:
        world.energy = full

    return refill


def _slot_run(world: Any, genomes: np.ndarray) -> Callable[[], None]:
    """One slot of ``world`` (its robots' energy full: :func:`_refill`)."""
    refill = _refill(world)

    def run() -> None:
        refill()
        world.run_slot(genomes, RECOVERY_STEPS, EVALUATION_STEPS)

    return run


def step_path(world: Any, genomes: np.ndarray, steps: int) -> Callable[[], None]:
    """The step path: ``steps`` calls of ``world.step``, each robot's perceptron computed
    with numpy in Python from the last readings (what a user stepping the world does; its
    robots' energy full: :func:`_refill`)."""
    n, s = world.n_robots, world.robot.n_sensors
    weights = genomes.reshape(n, 2, s + 1)
    w_in, bias = weights[:, :, :s], weights[:, :, s]
    refill = _refill(world)

    def run() -> None:
        refill()
        readings = world.readings
        for _ in range(steps):
            outputs = np.tanh(np.einsum("nos,ns->no", w_in, readings) + bias)
            readings = world.step(outputs)[0]

    return run


def run_bench(
    sizes: Sequence[int] = DEFAULT_SIZES,
    min_time: float = 0.5,
    repeats: int = 3,
    arena: str = DEFAULT_ARENA,
    robot: str | None = None,
    seed: int = 0,
    shared: bool = False,
    task: str | None = None,
    items: int | None = None,
) -> dict[str, Any]:
    """Robot-steps per second for each size on both paths, plus the conditions.

    ``shared``: all robots of a size in one arena (a swarm) rather than each in its own copy.
    ``task``: the task the robots are scored on (default ``avoid``); ``robot`` defaults to
    its robot. ``items``: the arena's energy items laid anew, this many at random (in a
    swarm's copies of the field, this many in each copy).
    """
    import numba

    from embevo.sim.radio import free_start_poses
    from embevo.sim.tasks import get_task
    from embevo.sim.world import (
        HASH_MIN_ROBOTS,
        PARALLEL_MIN_ROBOTS,
        THREADS_MIN_WORK,
        BatchWorld,
        thread_count,
    )

    compile_info = first_calls()
    the_task = get_task(task)
    the_arena = load_arena(arena)
    if items is not None:
        the_arena = with_items(the_arena, items, seed)
    spec = get_robot(robot or the_task.robot)
    rng = np.random.default_rng(seed)
    steps = RECOVERY_STEPS + EVALUATION_STEPS
    result: dict[str, Any] = {}
    arenas = {}
    for n in sizes:
        size_arena = swarm_arena(n) if shared and arena == SWARM_ARENA else the_arena
        if size_arena is not the_arena and items is not None:
            size_arena = with_items(size_arena, items * swarm_tiles(n), seed)
        arenas[n] = size_arena.name
        world = BatchWorld(size_arena, spec, n, shared=shared, task=the_task)
        if shared:
            world.reset(free_start_poses(size_arena, n, rng, spec.radius, 2.5 * spec.radius))
        else:
            world.reset(_free_poses(the_arena, spec.radius, n, rng))
        genomes = rng.uniform(-4.0, 4.0, (n, spec.n_genes))
        result[f"slot.{n}"] = round(_rate(_slot_run(world, genomes), n * steps, min_time, repeats))
        step_run = step_path(world, genomes, steps)
        result[f"step.{n}"] = round(_rate(step_run, n * steps, min_time, repeats))
    result["ns_per_robot_step"] = {
        key: round(1e9 / value, 1) for key, value in result.items() if value > 0
    }
    if not shared and task is None:  # the floor: a paper-sim robot alone in a maze copy
        floor_ns = floor(min_time, repeats)
        result["floor_ns_per_robot_step"] = floor_ns
        result["vs_floor"] = {
            key: round(ns / floor_ns["scalar"], 2)
            for key, ns in result["ns_per_robot_step"].items()
        }
    world = BatchWorld(the_arena, spec, 1, task=the_task)
    result["conditions"] = {
        "arena": the_arena.name,
        "task": the_task.name,
        "walls": the_arena.n_walls,
        "obstacles": int(the_arena.obstacles.shape[0]),
        "items": int(the_arena.items.shape[0]),
        "lights": int(the_arena.lights.shape[0]),
        "walls_per_grid_cell": round(world.mean_walls_per_cell, 2),
        "robot": spec.name,
        "sensors": spec.n_sensors,
        "robots": list(sizes),
        "shared": shared,
        "arena_per_size": arenas,
        "steps_per_slot": steps,
        "threads": thread_count(),
        "parallel_from_robots": PARALLEL_MIN_ROBOTS,
        "kernel_choice": (
            f"one thread (shared arena; neighbours by a cell list from {HASH_MIN_ROBOTS} robots;"
            f" beyond {SWARM_ROBOTS_PER_FIELD * 3 // 2} robots, copies of '{SWARM_ARENA}' side by"
            f" side, about {SWARM_ROBOTS_PER_FIELD} robots each)"
            if shared
            else f"by the slot's size: threads from {THREADS_MIN_WORK} robot-steps"
            f" and {PARALLEL_MIN_ROBOTS} robots, else one thread"
        ),
        "load_average_1min": round(os.getloadavg()[0], 2),
        "cpu_count": os.cpu_count(),
        "numba": numba.__version__,
        "min_time_s": min_time,
        "repeats": repeats,
        **compile_info,
    }
    return result


def floor_inputs(arena: str = DEFAULT_ARENA, seed: int = 0) -> dict[str, Any]:
    """What :func:`embevo.sim.floor.scalar_floor` takes: the poses of a real slot of 16
    robots (each in its own copy of ``arena``), each pose's walls (``lo``, ``hi`` into the
    grid's ``seg_idx``), the grid's walls, the robot model and a genome."""
    from embevo.sim.world import BatchWorld

    the_arena = load_arena(arena)
    spec = get_robot(DEFAULT_ROBOT)
    rng = np.random.default_rng(seed)
    world = BatchWorld(the_arena, spec, 16, parallel=False)
    world.reset(_free_poses(the_arena, spec.radius, 16, rng))
    genomes = rng.uniform(-4.0, 4.0, (16, spec.n_genes))
    poses = world.run_slot(genomes, RECOVERY_STEPS, EVALUATION_STEPS, trajectory=True)[1]
    poses = np.ascontiguousarray(poses.reshape(-1, 3))
    geo, model = world._geo, world._model
    ix = np.clip(np.floor((poses[:, 0] - geo.x0) * geo.inv_h).astype(np.int64), 0, geo.nx - 1)
    iy = np.clip(np.floor((poses[:, 1] - geo.y0) * geo.inv_h).astype(np.int64), 0, geo.ny - 1)
    ranges = geo.lists[geo.cell_list[iy * geo.nx + ix]]
    return {
        "poses": poses,
        "lo": ranges[:, 0].astype(np.int64),
        "hi": ranges[:, 1].astype(np.int64),
        "segs": geo.segs,
        "seg_idx": geo.seg_idx,
        "sensors": model.sensors,
        "genome": genomes[0],
        "radius": model.radius,
        "v_max": model.v_max,
        "w_max": model.w_max,
        "dt": model.dt,
    }


def floor(
    min_time: float = 0.2, repeats: int = 3, arena: str = DEFAULT_ARENA, seed: int = 0
) -> dict[str, float]:
    """The floor of a robot-step (:func:`embevo.sim.floor.scalar_floor`: the counted work
    alone, one robot-step after the other, one thread), in ns per robot-step (wall clock,
    as the paths, median of ``repeats``), at the poses of a real slot (``walls_per_step``:
    how many walls their cells list on average); ``chained``: the same work, each step
    waiting for the one before, as a robot's steps do."""
    from embevo.sim.floor import scalar_floor

    inputs = floor_inputs(arena, seed)
    n = len(inputs["poses"])
    ns = {}
    for key, chained in (("scalar", False), ("chained", True)):

        def run(chained: bool = chained) -> None:
            scalar_floor(**inputs, chained=chained)

        run()  # compile or load
        ns[key] = round(1e9 / _rate(run, n, min_time, repeats), 1)
    return {**ns, "walls_per_step": round(float(np.mean(inputs["hi"] - inputs["lo"])), 2)}


SWARM_ROBOTS_PER_FIELD = 50  # the density of ``embevo bench --swarm``: 50 robots in the field


def swarm_tiles(n_robots: int) -> int:
    """How many copies of the field :func:`swarm_arena` puts side by side."""
    return max(1, round(n_robots / SWARM_ROBOTS_PER_FIELD))


def with_items(arena: Arena, count: int, seed: int = 0) -> Arena:
    """``arena`` with ``count`` energy items laid at random (seed ``seed``) instead of its
    own, of its first item's radius, energy and regrow delay (or the forage arena's)."""
    from embevo.sim.items import random_layout

    template = arena.items[0, 2:] if arena.items.shape[0] else np.array([0.03, 0.25, 400.0])
    rows = np.empty((count, 5))
    rows[:, :2] = random_layout(arena, count, float(template[0]), seed)
    rows[:, 2:] = template
    return dataclasses.replace(arena, name=f"{arena.name}+{count} items", items=rows)


def swarm_arena(n_robots: int) -> Arena:
    """The field for up to 75 robots; beyond, copies of it side by side (closed rooms), about
    :data:`SWARM_ROBOTS_PER_FIELD` robots to each, so that a swarm keeps the field's density."""
    field = load_arena(SWARM_ARENA)
    tiles = swarm_tiles(n_robots)
    if tiles == 1:
        return field
    rows = math.isqrt(tiles)
    cols = math.ceil(tiles / rows)
    xmin, ymin, xmax, ymax = field.bounds
    w, h = xmax - xmin, ymax - ymin
    walls, obstacles, solids = [], [], []
    for r in range(rows):
        for c in range(cols):
            shift = np.array([c * w, r * h])
            walls.append(field.walls + np.tile(shift, 2))
            obstacles.append(field.obstacles + np.append(shift, 0.0))
            solids += [polygon + shift for polygon in field.solid_polygons]
    boundary = np.array([[xmin, ymin], [xmin + cols * w, ymin], [xmin + cols * w, ymin + rows * h],
                         [xmin, ymin + rows * h], [xmin, ymin]])  # fmt: skip
    return dataclasses.replace(
        field,
        name=f"{field.name}-{rows}x{cols}",
        walls=np.concatenate(walls),
        obstacles=np.concatenate(obstacles),
        boundary=boundary,
        solid_polygons=solids,
    )


def _open_arena_with_walls(n_walls: int, seed: int) -> Arena:
    """A 4 m square with ``n_walls`` random short interior walls (for the wall-scaling table)."""
    from embevo.sim.arena import parse_toml_arena

    rng = np.random.default_rng(seed)
    walls = []
    for _ in range(n_walls):
        x, y = rng.uniform(0.3, 3.7, 2)
        angle = rng.uniform(0, np.pi)
        half = 0.15
        walls.append(
            f"[[{x - half * np.cos(angle):.4f}, {y - half * np.sin(angle):.4f}],"
            f" [{x + half * np.cos(angle):.4f}, {y + half * np.sin(angle):.4f}]]"
        )
    text = (
        'name = "walls"\nboundary = [[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]]\n'
        f"walls = [{', '.join(walls)}]\n[poses]\n1 = [0.1, 0.1, 0]\n"
    )
    return parse_toml_arena(text, display=f"<{n_walls} random walls>")


def scaling(min_time: float = 0.3, seed: int = 0) -> dict[str, Any]:
    """Nanoseconds per robot-step as robots (independent and shared) and walls grow."""
    from embevo.sim.world import BatchWorld

    spec = get_robot(DEFAULT_ROBOT)
    rng = np.random.default_rng(seed)
    maze = load_arena(DEFAULT_ARENA)
    steps = RECOVERY_STEPS + EVALUATION_STEPS
    table: dict[str, Any] = {"robots_independent": {}, "robots_shared": {}, "walls": {}}

    def ns_per_robot_step(world: BatchWorld) -> float:
        n = world.n_robots
        genomes = rng.uniform(-4.0, 4.0, (n, spec.n_genes))
        rate = _rate(
            lambda: world.run_slot(genomes, RECOVERY_STEPS, EVALUATION_STEPS),
            n * steps,
            min_time,
            1,
        )
        return round(1e9 / rate, 1)

    for n in (1, 16, 256, 1024):
        world = BatchWorld(maze, spec, n)
        world.reset(_free_poses(maze, spec.radius, n, rng))
        table["robots_independent"][n] = ns_per_robot_step(world)
    big = _open_arena_with_walls(0, seed)
    for n in (1, 16, 64, 256):
        world = BatchWorld(big, spec, n, shared=True)
        poses: list[Any] = []
        while len(poses) < n:  # non-overlapping placement
            p = big.random_free_pose(rng, spec.radius)
            if all(np.hypot(p.x - q.x, p.y - q.y) >= 2.2 * spec.radius for q in poses):
                poses.append(p)
        world.reset(poses)
        table["robots_shared"][n] = ns_per_robot_step(world)
    for k in (0, 20, 80, 320, 1280):
        arena = _open_arena_with_walls(k, seed)
        world = BatchWorld(arena, spec, 1)
        world.reset(_free_poses(arena, spec.radius, 1, rng))
        table["walls"][arena.n_walls] = {
            "ns_per_robot_step": ns_per_robot_step(world),
            "walls_per_grid_cell": round(world.mean_walls_per_cell, 2),
        }
    return table


PROFILE_PARTS = ("controller", "collision", "rays", "fitness")


def _part_kernel() -> Any:
    """A compiled loop that runs one part of a step for every robot, ``repeats`` times."""
    from numba import njit

    from embevo.sim import kernels as K

    @njit(error_model="numpy")
    def run_part(part, repeats, genomes, outputs, geo, model, state, crowd):  # noqa: ANN001, ANN202
        geo, model, state, crowd = K.borrow(geo), K.borrow(model), K.borrow(state), K.borrow(crowd)
        out = np.empty(2)
        total = 0.0
        for _ in range(repeats):
            for i in range(state.pos.shape[0]):
                if part == 0:
                    K.perceptron_controller(genomes, state, i, out)
                    total += out[0]
                elif part == 1:
                    K.move_one(i, outputs[i, 0], outputs[i, 1], geo, model, state, crowd)
                elif part == 2:
                    K.sense_one(i, geo, model, state, crowd, False)
                else:
                    total += K.obstacle_avoidance(state, i, 0)
        return total

    return run_part


def profile(
    n_robots: int = 256, repeats: int = 5, arena: str = DEFAULT_ARENA, seed: int = 0
) -> dict[str, float]:
    """Where a robot-step's time goes, in CPU ns per robot-step (medians of ``repeats``): the
    controller, the move with its collision tests, the rays, the fitness, and the whole step
    of the one-thread slot kernel; ``other`` is the whole less the parts (loop, bookkeeping).

    Each part runs alone over the robots' poses after a slot (the move drives them on with
    the perceptron's outputs of that moment), each robot in its own copy of the arena."""
    from embevo.sim.world import BatchWorld

    the_arena = load_arena(arena)
    spec = get_robot(DEFAULT_ROBOT)
    rng = np.random.default_rng(seed)
    world = BatchWorld(the_arena, spec, n_robots, parallel=False)
    world.reset(_free_poses(the_arena, spec.radius, n_robots, rng))
    genomes = rng.uniform(-4.0, 4.0, (n_robots, spec.n_genes))
    steps = RECOVERY_STEPS + EVALUATION_STEPS
    run_part = _part_kernel()
    bundles = world._bundles()
    times: dict[str, list[float]] = {key: [] for key in ("whole_step", *PROFILE_PARTS)}
    world.run_slot(genomes, RECOVERY_STEPS, EVALUATION_STEPS)  # compile, and spread the robots
    for k in range(len(PROFILE_PARTS)):
        run_part(k, 1, genomes, world.perceptron_outputs(genomes), *bundles)
    for _ in range(max(1, repeats)):
        start = time.process_time()
        world.run_slot(genomes, RECOVERY_STEPS, EVALUATION_STEPS)
        times["whole_step"].append((time.process_time() - start) / (steps * n_robots))
        outputs = world.perceptron_outputs(genomes)
        for k, part in enumerate(PROFILE_PARTS):
            start = time.process_time()
            run_part(k, steps, genomes, outputs, *bundles)
            times[part].append((time.process_time() - start) / (steps * n_robots))
    result = {key: round(float(np.median(value)) * 1e9, 1) for key, value in times.items()}
    result["other"] = round(result["whole_step"] - sum(result[p] for p in PROFILE_PARTS), 1)
    return result
