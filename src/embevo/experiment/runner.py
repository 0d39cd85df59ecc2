"""Run an experiment: every run of every algorithm, in chunks of `checkpoint_every` slots.

A *task* advances a group of runs by one chunk: it rebuilds each run's algorithm from its
checkpoint, puts the robots back in one `BatchWorld` exactly as they were (each in its own
copy of the arena, or sharing one for a swarm), runs the chunk's slots (ask, one compiled
`run_slot` for the whole batch, tell) and returns the slot rows and the new checkpoints. The driver writes each task's
result to the database in one transaction. Tasks run in this process, in a process pool
(`--jobs N`) or as Ray tasks (`--backend ray`); as the runs are independent and every
random stream is spawned from the root seed, the results are the same in every case.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from embevo.errors import EmbevoError
from embevo.experiment import algorithms, seeding
from embevo.experiment.config import EXPERIMENT_ALGORITHM_KEYS, ExperimentConfig, validate
from embevo.experiment.store import Store


@dataclass
class RunChunk:
    """What a task needs to advance one run by one chunk."""

    run_id: int
    label: str
    run_index: int
    slot: int  # slots done so far (a multiple of checkpoint_every, or the end)
    state: dict[str, Any]  # {"algorithm": its state_dict(), "lineage": origin robot, ...}
    pose: list[float]
    swarm: int | None = None  # with several robots per run: which swarm, which robot
    robot: int | None = None


@dataclass
class ChunkResult:
    run_id: int
    slot_rows: list[tuple]
    slot: int
    state: dict[str, Any]
    pose: list[float]
    hall_of_fame: list[dict[str, Any]] | None  # set when the run ended
    lineage_rows: list[tuple[int, int, int]] = field(default_factory=list)


@lru_cache(maxsize=8)
def arena_and_robot(arena: str, robot: str) -> tuple[Any, Any]:
    """The loaded arena and robot preset of a config (cached: tasks ask for them often)."""
    from embevo.sim import get_robot, load_arena

    return load_arena(arena), get_robot(robot)


def make_algorithm(config: ExperimentConfig, label: str, run_index: int, n_genes: int) -> Any:
    spec = {k: v for k, v in config.algorithms[label].items() if k not in EXPERIMENT_ALGORITHM_KEYS}
    return algorithms.make(
        config.algorithms[label]["type"],
        spec,
        n_genes=n_genes,
        seed=seeding.algorithm_seed(config["seed"], label, run_index),
        slots=config["slots"],
    )


def hall_of_fame_dicts(algo: Any) -> list[dict[str, Any]]:
    return [
        {
            "genome": list(e.genome),
            "score": e.score,
            "evaluations": e.evaluations,
            "adopted_at": e.adopted_at,
            "ended_by": e.ended_by,
        }
        for e in algo.hall_of_fame
    ]


def slot_row(run_id: int, slot: int, kind: str, fitness: float, event: str, algo: Any) -> tuple:
    return (
        run_id,
        slot,
        kind,
        fitness,
        event,
        algo.champion_fitness,
        algo.sigma,
        algo.reevaluations,
    )


def advance(config_data: dict[str, Any], chunks: list[RunChunk]) -> list[ChunkResult]:
    """Advance each run in `chunks` (all at the same slot) by one checkpoint interval."""
    config = validate(config_data)
    if config["robots"] > 1:
        from embevo.experiment.swarm import advance_swarm

        swarms: dict[tuple[str, int], list[RunChunk]] = {}
        for c in chunks:
            swarms.setdefault((c.label, c.swarm), []).append(c)
        results = []
        for members in swarms.values():
            results.extend(advance_swarm(config, sorted(members, key=lambda c: c.robot)))
        return results
    return _advance_independent(config, chunks)


def _advance_independent(config: ExperimentConfig, chunks: list[RunChunk]) -> list[ChunkResult]:
    """One robot per run: every run in its own copy of the arena, stepped as one batch."""
    _, robot = arena_and_robot(config["arena"], config["robot"])
    start, end = chunk_span(config, chunks[0].slot)
    live = [algorithms.rebuild(c.state["algorithm"]) for c in chunks]
    world = make_world(config, chunks)
    rows: list[list[tuple]] = [[] for _ in chunks]
    genomes = np.empty((len(chunks), robot.n_genes))
    for slot in range(start, end):
        kinds = []
        for i, algo in enumerate(live):
            genomes[i] = algo.ask()
            kinds.append(algo.candidate_kind)
        fitness = world.run_slot(genomes, config["recovery_steps"], config["evaluation_steps"])
        for i, algo in enumerate(live):
            f = float(fitness[i])
            rows[i].append(slot_row(chunks[i].run_id, slot, kinds[i], f, algo.tell(f), algo))
    after = world.get_state()
    results = []
    for i, (chunk, algo) in enumerate(zip(chunks, live, strict=True)):
        hall = None
        if end == config["slots"]:
            algo.finish()
            hall = hall_of_fame_dicts(algo)
        state = {"algorithm": algo.state_dict(), "world": robot_state(after, i)}
        results.append(
            ChunkResult(chunk.run_id, rows[i], end, state, after["poses"][i].tolist(), hall)
        )
    return results


def make_world(config: ExperimentConfig, chunks: list[RunChunk], *, shared: bool = False) -> Any:
    """One batch world for these runs, each robot exactly as its checkpoint left it: pose,
    current readings, last speeds and noise stream. So a run goes on the same whatever
    the batch it is in, the checkpoint spacing or a resume. A fresh run starts at its
    start pose with a noise stream spawned from the root seed."""
    from embevo.sim import BatchWorld

    arena, robot = arena_and_robot(config["arena"], config["robot"])
    world = BatchWorld(
        arena,
        robot,
        len(chunks),
        shared=shared,
        sensor_noise=config["sensor_noise"],
        motor_noise=config["motor_noise"],
        noise_seeds=[seeding.noise_sequence(config["seed"], c.label, c.run_index) for c in chunks],
    )
    world.reset(np.array([c.pose for c in chunks], dtype=np.float64))
    state = world.get_state()
    for i, chunk in enumerate(chunks):
        for key, value in chunk.state.get("world", {}).items():
            state[key][i] = value
    world.set_state(state)
    return world


def robot_state(world_state: dict[str, np.ndarray], i: int) -> dict[str, Any]:
    """Robot `i`'s part of a world state, as JSON-able plain data."""
    return {key: value[i].tolist() for key, value in world_state.items()}


def chunk_span(config: ExperimentConfig, start: int) -> tuple[int, int]:
    """The slots [start, end) of the checkpoint interval that begins at `start`."""
    return start, min(start + config["checkpoint_every"], config["slots"])


# -- setting up and resuming ------------------------------------------------------------


def plan_runs(config: ExperimentConfig) -> list[dict[str, Any]]:
    """Every run with its seed, start pose and initial state; nothing is written, so that
    a bad arena, start pose or placement is refused before any file exists."""
    arena, robot = arena_and_robot(config["arena"], config["robot"])
    n = config["robots"]
    plans = []
    for label in config.algorithms:
        for index in range(config["runs"]):
            poses = _start_poses(config, arena, robot, label, index)
            for k in range(n):
                run_index = index * n + k  # each robot its own seeds
                algo = make_algorithm(config, label, run_index, robot.n_genes)
                plans.append(
                    {
                        "label": label,
                        "run_index": run_index,
                        "seed": algo.seed,
                        "start": (float(poses[k][0]), float(poses[k][1]), float(poses[k][2])),
                        "swarm": index if n > 1 else None,
                        "robot": k if n > 1 else None,
                        "state": {"algorithm": algo.state_dict(), "lineage": k},
                    }
                )
    return plans


def create_runs(store: Store, plans: list[dict[str, Any]]) -> None:
    """Register the planned runs, each with its initial checkpoint."""
    for plan in plans:
        run_id = store.add_run(
            plan["label"],
            plan["run_index"],
            plan["seed"],
            plan["start"],
            swarm=plan["swarm"],
            robot=plan["robot"],
        )
        store.save_chunk(run_id, [], 0, plan["state"], list(plan["start"]), None)


def _start_poses(
    config: ExperimentConfig, arena: Any, robot: Any, label: str, index: int
) -> np.ndarray:
    """The start poses of run `index` of `label`: one per robot."""
    rng = seeding.start_pose_rng(config["seed"], label, index)
    if config["robots"] > 1:
        from embevo.sim.radio import free_start_poses

        if config["start"] != "random":
            raise EmbevoError(
                "config key 'start': several robots start at random free poses; use 'random'"
            )
        return free_start_poses(arena, config["robots"], rng, robot.radius)
    if config["start"] == "random":
        pose = arena.random_free_pose(rng, robot.radius)
    else:
        if config["start"] not in arena.pose_names:
            raise EmbevoError(
                f"config key 'start': arena '{arena.name}' has no pose {config['start']!r} "
                f"(it has {', '.join(arena.pose_names)}, or use 'random')"
            )
        pose = arena.poses[arena.pose_names.index(config["start"])]
    return np.array([[pose.x, pose.y, pose.heading]])


def pending_chunks(store: Store) -> list[RunChunk]:
    chunks = []
    for run in store.runs():
        if run["finished"]:
            continue
        slot, state, pose = store.checkpoint(run["run_id"])
        chunks.append(
            RunChunk(
                run["run_id"],
                run["algorithm"],
                run["run_index"],
                slot,
                state,
                pose,
                run["swarm"],
                run["robot"],
            )
        )
    return chunks


def _groups(chunks: list[RunChunk], jobs: int) -> list[list[RunChunk]]:
    """Split runs at the same slot into about `jobs` groups of similar size; a swarm's
    robots always stay together (they share an arena)."""
    units: dict[tuple, list[RunChunk]] = {}
    for c in chunks:
        key = (c.slot, c.label, c.swarm) if c.swarm is not None else (c.slot, c.run_id)
        units.setdefault(key, []).append(c)
    by_slot: dict[int, list[list[RunChunk]]] = {}
    for key, unit in units.items():
        by_slot.setdefault(key[0], []).append(unit)
    groups = []
    for same in by_slot.values():
        n = max(1, min(jobs, len(same)))
        for i in range(n):
            groups.append([c for unit in same[i::n] for c in unit])
    return groups


# -- executing tasks ----------------------------------------------------------------------


def _local_map(
    config_data: dict[str, Any], groups: list[list[RunChunk]], pool: Any
) -> Iterator[list[ChunkResult]]:
    if pool is None:
        for group in groups:
            yield advance(config_data, group)
    else:
        futures = [pool.submit(advance, config_data, g) for g in groups]
        for f in futures:
            yield f.result()


def _ray_map(
    config_data: dict[str, Any], groups: list[list[RunChunk]]
) -> Iterator[list[ChunkResult]]:
    import ray

    remote = ray.remote(advance)
    refs = [remote.remote(config_data, g) for g in groups]
    for ref in refs:
        yield ray.get(ref)


def execute(
    store: Store,
    *,
    jobs: int = 1,
    backend: str = "local",
    progress: Callable[[int, int, int], None] | None = None,
) -> None:
    """Run every unfinished run of the experiment in `store` to its end."""
    config = store.config()
    config_data = config.to_dict()
    total_slots = len(store.runs()) * config["slots"]
    pool = None
    if backend == "ray":
        try:
            import ray
        except ImportError:
            raise EmbevoError("--backend ray needs Ray: pip install 'embevo[ray]'") from None
        if not ray.is_initialized():
            import logging

            joining = _ray_address_given()
            ray.init(
                address="auto" if joining else None,
                num_cpus=None if joining else jobs,
                logging_level=logging.ERROR,
                log_to_driver=False,
            )
    elif jobs > 1:
        import multiprocessing

        pool = ProcessPoolExecutor(
            max_workers=jobs, mp_context=multiprocessing.get_context("spawn")
        )
    try:
        while True:
            chunks = pending_chunks(store)
            if not chunks:
                break
            groups = _groups(chunks, jobs)
            results = (
                _ray_map(config_data, groups)
                if backend == "ray"
                else _local_map(config_data, groups, pool)
            )
            for group_results in results:
                store.save_chunks(
                    (r.run_id, r.slot_rows, r.slot, r.state, r.pose, r.hall_of_fame, r.lineage_rows)
                    for r in group_results
                )
                if progress is not None:
                    runs = store.runs()
                    progress(
                        sum(r["slots_done"] for r in runs),
                        total_slots,
                        sum(r["finished"] for r in runs),
                    )
    finally:
        if pool is not None:
            pool.shutdown()


def _ray_address_given() -> bool:
    import os

    return bool(os.environ.get("RAY_ADDRESS"))


# -- progress on a terminal -----------------------------------------------------------------


class Progress:
    """A rich progress bar (runs done, slots per second, time left) when stderr is a terminal."""

    def __init__(self, title: str, n_runs: int, *, quiet: bool = False) -> None:
        self.enabled = not quiet and sys.stderr.isatty()
        self.n_runs = n_runs
        self.start = time.perf_counter()
        self._bar = None
        if self.enabled:
            from rich.progress import (
                BarColumn,
                TextColumn,
                TimeRemainingColumn,
            )
            from rich.progress import Progress as RichProgress

            self._bar = RichProgress(
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                TextColumn("{task.fields[runs]}"),
                TextColumn("{task.fields[rate]}"),
                TimeRemainingColumn(),
                transient=False,
            )
            self._task = self._bar.add_task(title, total=1, runs="", rate="")
            self._bar.start()

    def __call__(self, slots_done: int, total_slots: int, runs_done: int) -> None:
        if self._bar is None:
            return
        rate = slots_done / max(time.perf_counter() - self.start, 1e-9)
        self._bar.update(
            self._task,
            total=total_slots,
            completed=slots_done,
            runs=f"runs {runs_done}/{self.n_runs}",
            rate=f"{rate:,.0f} slots/s",
        )

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()


def new_experiment(folder: Path, config: ExperimentConfig) -> Store:
    """Create the experiment's folder and database and register its runs."""
    from embevo import __version__

    if (folder / "results.sqlite").exists():
        raise EmbevoError(
            f"{folder}: already holds an experiment (use `embevo run --resume {folder}`)"
        )
    plans = plan_runs(config)
    store = Store(folder, create=True)
    store.set_meta("config", config.to_dict())
    store.set_meta("embevo_version", __version__)
    create_runs(store, plans)
    return store
