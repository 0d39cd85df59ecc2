"""Run an experiment: every run of every algorithm, in chunks of `checkpoint_every` slots.

The runs are split into *batches* (a swarm's robots always in one). A batch lives in memory
for the whole run: its algorithms and its `BatchWorld` (each robot in its own copy of the
arena, or all sharing one for a swarm) go on from chunk to chunk; they are rebuilt from the
database only when a run starts or resumes (`--resume`). Each chunk of each batch returns
what changed: the new slot rows, the hall-of-fame entries closed in the chunk (drained out
of the live algorithm, so that an unbounded hall of fame lives in the database, not in
memory) and the small live state, which the single writer (this process) saves in one
transaction. So a chunk's cost does not grow with the run's length.

Batches run in this process (`--jobs 1`), in long-lived worker processes that stream their
chunks back (`--jobs N`), or in Ray actors (`--backend ray`); as the runs are independent
and every random stream is spawned from the root seed, the results are the same in every
case.
"""

from __future__ import annotations

import os
import pickle
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from embevo.errors import EmbevoError
from embevo.experiment import algorithms, lifecycle, seeding
from embevo.experiment.config import EXPERIMENT_ALGORITHM_KEYS, ExperimentConfig, validate
from embevo.experiment.ray_backend import start_ray
from embevo.experiment.store import ClosedEntry, Store


@dataclass
class RunChunk:
    """Where a run stands: what a batch needs to (re)build it."""

    run_id: int
    label: str
    run_index: int
    slot: int  # slots done so far
    state: dict[str, Any]  # {"algorithm": its state_dict(), "lineage": origin robot, ...}
    pose: list[float]
    swarm: int | None = None  # with several robots per run: which swarm, which robot
    robot: int | None = None


@dataclass
class ChunkResult:
    """What one chunk of one run changed."""

    run_id: int
    slot_rows: list[tuple]
    slot: int  # slots done after the chunk
    state: dict[str, Any]  # the live state, closed hall-of-fame entries left out
    pose: list[float]
    closed: list[ClosedEntry]  # the hall-of-fame entries closed in the chunk
    finished: bool = False
    hall_of_fame_size: int | None = None  # the run's bound on its hall (None: keeps all)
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


def rebuild_algorithm(state: Any) -> Any:
    """The live algorithm of a checkpoint's algorithm state (ValueError if it is not one):
    a core algorithm or an external one (`embevo.experiment.algorithms`)."""
    return algorithms.rebuild(state)


def take_closed(algo: Any) -> list[ClosedEntry]:
    """Drain the closed hall-of-fame entries out of a live algorithm, best first.

    The algorithms never read their closed entries to decide anything, so a run goes on
    exactly the same without them; the database keeps them (and keeps a bounded hall's best
    K at the run's end, the same K the algorithm would have kept)."""
    hall = getattr(algo, "_hall", None)
    if not isinstance(hall, list):
        return []
    closed = [(e.score, e.evaluations, e.adopted_at, e.ended_by, list(e.genome)) for e in hall]
    hall.clear()
    return closed


def final_entries(algo: Any) -> list[ClosedEntry]:
    """After `finish()`: every entry not yet drained (all of them for an algorithm whose
    hall of fame is not a drainable `_hall` list)."""
    if isinstance(getattr(algo, "_hall", None), list):
        return take_closed(algo)
    return [
        (e.score, e.evaluations, e.adopted_at, e.ended_by, list(e.genome))
        for e in algo.hall_of_fame
    ]


def algorithm_state(algo: Any) -> dict[str, Any] | None:
    """The algorithm's live state (None for an algorithm that cannot checkpoint)."""
    state_dict = getattr(algo, "state_dict", None)
    return None if state_dict is None else state_dict()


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


def brain(config: ExperimentConfig | dict[str, Any]) -> dict[str, Any]:
    """The BatchWorld keywords of a config's controller and fitness (older databases hold
    neither key: the paper's perceptron and fitness)."""
    data = config.data if isinstance(config, ExperimentConfig) else config
    return {
        "controller": data.get("controller", "perceptron"),
        "hidden": data.get("hidden") or None,
        "fitness": data.get("fitness"),
    }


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
        **brain(config),
    )
    world.reset(np.array([c.pose for c in chunks], dtype=np.float64))
    state = world.get_state()
    for i, chunk in enumerate(chunks):
        for key, value in chunk.state.get("world", {}).items():
            if key not in state or np.shape(value) != state[key][i].shape:
                raise EmbevoError(
                    f"run {chunk.run_id}: its checkpoint's world state {key!r} is not one of"
                    f" {sorted(state)} with the shape {state.get(key, state['poses'])[i].shape}"
                )
            state[key][i] = value
    world.set_state(state)
    return world


def robot_state(world_state: dict[str, np.ndarray], i: int) -> dict[str, Any]:
    """Robot `i`'s part of a world state, as JSON-able plain data."""
    return {key: value[i].tolist() for key, value in world_state.items()}


def chunk_span(config: ExperimentConfig, start: int) -> tuple[int, int]:
    """The slots [start, end) of the checkpoint interval that begins at `start`."""
    return start, min(start + config["checkpoint_every"], config["slots"])


# -- batches: runs alive in memory from chunk to chunk -------------------------------------


class IndependentBatch:
    """Runs with one robot each, every one in its own copy of the arena, stepped as one batch."""

    def __init__(self, config: ExperimentConfig, chunks: list[RunChunk]) -> None:
        self.config = config
        self.chunks = chunks
        self.slot = chunks[0].slot
        self.algorithms = [rebuild_algorithm(c.state["algorithm"]) for c in chunks]
        self.world = make_world(config, chunks)
        self.n_genes = algorithms.genome_length(config.data)

    @property
    def done(self) -> bool:
        return self.slot >= self.config["slots"]

    def advance(self) -> list[ChunkResult]:
        """The next chunk of every run of the batch."""
        config, chunks, algorithms = self.config, self.chunks, self.algorithms
        start, end = chunk_span(config, self.slot)
        rows: list[list[tuple]] = [[] for _ in chunks]
        genomes = np.empty((len(chunks), self.n_genes))
        for slot in range(start, end):
            kinds = []
            for i, algo in enumerate(algorithms):
                genomes[i] = algo.ask()
                kinds.append(algo.candidate_kind)
            fitness = run_slot(
                self.world, genomes, config["recovery_steps"], config["evaluation_steps"]
            )
            for i, algo in enumerate(algorithms):
                f = float(fitness[i])
                rows[i].append(slot_row(chunks[i].run_id, slot, kinds[i], f, algo.tell(f), algo))
        self.slot = end
        after = self.world.get_state()
        return [
            finish_chunk(
                chunk,
                algo,
                rows[i],
                end,
                end == config["slots"],
                {"world": robot_state(after, i)},
                after["poses"][i].tolist(),
            )
            for i, (chunk, algo) in enumerate(zip(chunks, algorithms, strict=True))
        ]


def finish_chunk(
    chunk: RunChunk,
    algo: Any,
    rows: list[tuple],
    end: int,
    finished: bool,
    extra_state: dict[str, Any],
    pose: list[float],
    lineage_rows: list[tuple[int, int, int]] | None = None,
) -> ChunkResult:
    """A run's chunk result: its closed entries drained, its small live state taken."""
    if finished:
        algo.finish()
        closed = take_closed(algo) + final_entries(algo)
    else:
        closed = take_closed(algo)
    return ChunkResult(
        chunk.run_id,
        rows,
        end,
        {"algorithm": algorithm_state(algo), **extra_state},
        pose,
        closed,
        finished,
        getattr(algo, "hall_of_fame_size", None),
        lineage_rows or [],
    )


def make_batch(config: ExperimentConfig, chunks: list[RunChunk]) -> Any:
    if config["robots"] > 1:
        from embevo.experiment.swarm import SwarmBatch

        return SwarmBatch(config, sorted(chunks, key=lambda c: c.robot))
    return IndependentBatch(config, chunks)


class Worker:
    """Some batches, alive for the whole run: `step()` advances each by one chunk."""

    def __init__(self, config_data: dict[str, Any], groups: list[list[RunChunk]]) -> None:
        config = validate(config_data)
        self.batches = [make_batch(config, g) for g in _split_swarms(config, groups)]

    @property
    def done(self) -> bool:
        return all(b.done for b in self.batches)

    def step(self) -> list[list[ChunkResult]] | None:
        """One chunk of every unfinished batch (a list of results per batch: each list is
        saved in one transaction), or None when every batch is done."""
        out = [b.advance() for b in self.batches if not b.done]
        return out or None


def _split_swarms(config: ExperimentConfig, groups: list[list[RunChunk]]) -> list[list[RunChunk]]:
    """A group of several swarms is one batch per swarm (each shares its own arena)."""
    if config["robots"] <= 1:
        return groups
    out = []
    for group in groups:
        swarms: dict[tuple[str, int | None], list[RunChunk]] = {}
        for c in group:
            swarms.setdefault((c.label, c.swarm), []).append(c)
        out.extend(swarms.values())
    return out


# -- setting up and resuming ------------------------------------------------------------


def plan_runs(config: ExperimentConfig, *, first_only: bool = False) -> list[dict[str, Any]]:
    """Every run with its seed, start pose and initial state; nothing is written, so that
    a bad arena, start pose or placement is refused before any file exists. `first_only`:
    the first run of each algorithm (a quick check of a sweep's many cells)."""
    arena, robot = arena_and_robot(config["arena"], config["robot"])
    n = config["robots"]
    plans = []
    for label in config.algorithms:
        for index in range(1 if first_only else config["runs"]):
            poses = _start_poses(config, arena, robot, label, index)
            for k in range(n):
                run_index = index * n + k  # each robot its own seeds
                algo = make_algorithm(
                    config, label, run_index, algorithms.genome_length(config.data)
                )
                plans.append(
                    {
                        "label": label,
                        "run_index": run_index,
                        "seed": algo.seed,
                        "start": (float(poses[k][0]), float(poses[k][1]), float(poses[k][2])),
                        "swarm": index if n > 1 else None,
                        "robot": k if n > 1 else None,
                        "state": {"algorithm": algorithm_state(algo), "lineage": k},
                    }
                )
    return plans


def _start_poses(
    config: ExperimentConfig, arena: Any, robot: Any, label: str, index: int
) -> np.ndarray:
    """The start poses of run `index` of `label`: one per robot."""
    return start_poses(
        config["seed"], config["start"], config["robots"], arena, robot, label, index
    )


def start_poses(
    root: int, start: str, robots: int, arena: Any, robot: Any, label: str, index: int
) -> np.ndarray:
    """The start poses of run `index` of `label` (root seed `root`, config key `start`,
    `robots` robots): one per robot. `embevo hil` places its robot with it too."""
    rng = seeding.start_pose_rng(root, label, index)
    if robots > 1:
        from embevo.sim.radio import free_start_poses

        if start != "random":
            raise EmbevoError(
                "config key 'start': several robots start at random free poses; use 'random'"
            )
        return free_start_poses(arena, robots, rng, robot.radius)
    if start == "random":
        pose = arena.random_free_pose(rng, robot.radius)
    else:
        if start not in arena.pose_names:
            raise EmbevoError(
                f"config key 'start': arena '{arena.name}' has no pose {start!r} "
                f"(it has {', '.join(arena.pose_names)}, or use 'random')"
            )
        pose = arena.poses[arena.pose_names.index(start)]
    return np.array([[pose.x, pose.y, pose.heading]])


def pending_chunks(store: Store) -> list[RunChunk]:
    """Where every unfinished run stands, each checkpoint checked (a clear error naming the
    database and the run if it is damaged). Reads only the small live states: linear in
    the number of runs, whatever their length."""
    chunks = []
    for run in store.runs():
        if run["finished"]:
            continue
        found = store.checkpoint(run["run_id"])
        where = f"{store.path}: run {run['run_id']}"
        if found is None:
            raise EmbevoError(f"{where} has no checkpoint (not made by `embevo run`?)")
        slot, state, pose = found
        try:
            if not isinstance(state, dict) or state.get("algorithm") is None:
                raise ValueError("its checkpoint holds no algorithm state")
            rebuild_algorithm(state["algorithm"])
            if not isinstance(state.get("world", {}), dict):
                raise ValueError("its checkpoint's world state is not a table")
            if not (isinstance(pose, list) and len(pose) == 3):
                raise ValueError(f"its checkpoint's pose must be [x, y, heading], got {pose!r}")
            if not isinstance(slot, int) or slot != run["slots_done"]:
                raise ValueError(
                    f"its checkpoint is at slot {slot!r}, the run at {run['slots_done']}"
                )
        except (ValueError, TypeError, KeyError, AttributeError) as error:
            raise EmbevoError(f"{where}: {error}") from None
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


def _shares(groups: list[list[RunChunk]], jobs: int) -> list[list[list[RunChunk]]]:
    """The groups dealt out to at most `jobs` workers."""
    shares = [groups[i::jobs] for i in range(jobs)]
    return [s for s in shares if s]


# -- executing: streams of chunk results -------------------------------------------------


def _stream_here(
    config_data: dict[str, Any], groups: list[list[RunChunk]]
) -> Iterator[list[ChunkResult]]:
    worker = Worker(config_data, groups)
    while (out := worker.step()) is not None:
        yield from out


def _worker_main(config_data: dict[str, Any], groups: list[list[RunChunk]], queue: Any) -> None:
    """A worker process (started by `lifecycle.run_as_worker`, so dying with its parent):
    its batches, stepped chunk by chunk, each chunk sent to the writer."""
    try:
        worker = Worker(config_data, groups)
        while (out := worker.step()) is not None:
            for results in out:
                queue.put(("results", results))
        queue.put(("done", None))
    except EmbevoError as error:
        queue.put(("error", str(error)))
    except BaseException:  # noqa: BLE001 - reported to the parent, which raises it
        import traceback

        queue.put(("crash", traceback.format_exc()))


def _stream_processes(
    config_data: dict[str, Any], groups: list[list[RunChunk]], jobs: int
) -> Iterator[list[ChunkResult]]:
    """Long-lived worker processes (spawned, dying with this one), streaming their chunks."""
    import multiprocessing
    import queue as queues

    context = multiprocessing.get_context("spawn")
    lifecycle.quiet_tracker()
    shares = _shares(groups, jobs)
    channel = context.Queue(maxsize=8 * len(shares))  # back-pressure: the writer sets the pace
    workers = [
        context.Process(
            target=lifecycle.run_as_worker,  # dies with us before its heavy imports
            args=(os.getpid(), pickle.dumps((_worker_main, (config_data, share))), channel),
            daemon=True,
        )
        for share in shares
    ]
    try:
        with lifecycle.spawning():
            for w in workers:
                w.start()
        running = len(workers)
        while running:
            try:
                kind, payload = channel.get(timeout=1.0)
            except queues.Empty:
                dead = [w for w in workers if w.exitcode not in (None, 0)]
                if dead:
                    raise EmbevoError(
                        f"a worker process died (exit code {dead[0].exitcode}); "
                        "the results so far are saved: go on with `embevo run --resume`"
                    ) from None
                continue
            if kind == "results":
                yield payload
            elif kind == "done":
                running -= 1
            elif kind == "error":
                raise EmbevoError(payload)
            else:
                raise RuntimeError(f"a worker process failed:\n{payload}")
    finally:
        started = [w for w in workers if w.pid is not None]  # a stop may come while spawning
        for w in started:
            if w.is_alive():
                w.terminate()
        for w in started:
            w.join(timeout=5)
            if w.is_alive():
                w.kill()
                w.join()
        channel.close()
        channel.cancel_join_thread()


def _stream_ray(
    config_data: dict[str, Any], groups: list[list[RunChunk]], jobs: int
) -> Iterator[list[ChunkResult]]:
    """One Ray actor per share of the batches, each asked for its next chunk in turn."""
    import ray

    actor_class = ray.remote(num_cpus=1)(Worker)
    actors = [actor_class.remote(config_data, share) for share in _shares(groups, jobs)]
    try:
        pending = {a.step.remote(): a for a in actors}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            actor = pending.pop(ready[0])
            out = ray.get(ready[0])
            if out is None:
                continue
            yield from out
            pending[actor.step.remote()] = actor
    finally:
        for a in actors:
            ray.kill(a)


# Robot-steps per compiled call: a long slot runs in pieces of about this many (about 0.02 s
# of CPU each with the paper's robot; the call itself costs some 50 us), and Python, which
# looks at Ctrl-C and SIGTERM only between them, stops a run within one piece.
PIECE_STEPS = 50_000


_stop = threading.Event()  # set by a Ctrl-C or SIGTERM handler (`embevo run`)


def request_stop() -> None:
    """Ask the run in this process to stop at its next slot or piece of a slot."""
    _stop.set()


def clear_stop() -> None:
    _stop.clear()


def _check_stop() -> None:
    if _stop.is_set():
        raise KeyboardInterrupt


def run_slot(world: Any, genomes: np.ndarray, recovery_steps: int, evaluation_steps: int) -> Any:
    """One slot of `world`, in pieces of about `PIECE_STEPS` robot-steps when longer: each
    piece goes on from the last one's fitness, bit-identical to one `world.run_slot`.
    A stop asked for (`request_stop`) is honoured before each piece."""
    steps = recovery_steps + evaluation_steps
    piece = max(1, PIECE_STEPS // world.n_robots)
    _check_stop()
    if steps <= piece:
        return world.run_slot(genomes, recovery_steps, evaluation_steps)
    fitness = np.zeros(world.n_robots)
    for start in range(0, steps, piece):
        stop = min(start + piece, steps)
        fitness = world.run_slot_part(genomes, recovery_steps, start, stop, fitness)
        _check_stop()
    return fitness


def execute(
    store: Store,
    *,
    jobs: int = 1,
    backend: str = "local",
    progress: Callable[[int, int, int], None] | None = None,
) -> None:
    """Run every unfinished run of the experiment in `store` to its end.

    The folder is locked for the whole run (a second writer is refused); `store` keeps the
    lock if it already held it."""
    locked_here = not store.locked
    store.lock()
    try:
        config = store.config()
        config_data = config.to_dict()
        planned = len(config.algorithms) * config["runs"] * config["robots"]
        n_runs = len(store.runs())
        if n_runs != planned:
            raise EmbevoError(
                f"{store.path}: holds {n_runs} runs but its config plans {planned} "
                "(a damaged database, or not made by `embevo run`)"
            )
        total_slots = n_runs * config["slots"]
        chunks = pending_chunks(store)
        store.save_progress([])  # an experiment whose runs all ended gets its hall of fame
        if not chunks:
            return
        groups = _groups(chunks, jobs)
        if backend == "ray":
            start_ray(jobs)
            stream = _stream_ray(config_data, groups, jobs)
        elif jobs > 1:
            stream = _stream_processes(config_data, groups, jobs)
        else:
            stream = _stream_here(config_data, groups)
        try:
            for results in stream:
                lifecycle.check_parent()  # a worker of a sweep writes nothing once orphaned
                store.save_progress(results)
                if progress is not None:
                    done, finished = store.progress()
                    progress(done, total_slots, finished)
        except EmbevoError as error:
            if str(store.path) in str(error):
                raise
            raise EmbevoError(f"{store.path}: {error}") from None
        finally:
            stream.close()
    finally:
        if locked_here:
            store.release_lock()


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


# -- a new experiment, made whole or not at all ----------------------------------------------

_BUILDING = ".results.sqlite.building"  # the database while it is made, renamed when complete


def new_experiment(folder: Path, config: ExperimentConfig) -> Store:
    """Create the experiment's folder and database with every run registered, atomically:
    the database is built under a temporary name and renamed only once complete, so a
    start killed at any moment leaves either no experiment or a whole, resumable one. The
    returned store holds the folder's lock (a second writer is refused)."""
    from embevo import __version__
    from embevo.experiment.lock import FolderLock
    from embevo.experiment.preflight import check_resources

    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise EmbevoError(f"--out {folder}: is a file, not a folder")
    if _holds_database(folder):
        raise EmbevoError(
            f"{folder}: already holds an experiment (use `embevo run --resume {folder}`)"
        )
    refuse_foreign(folder)
    check_resources(config, folder)  # memory and disk: refused before anything is written
    plans = plan_runs(config)
    made_folder = not folder.exists()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise EmbevoError(f"--out {folder}: cannot make the folder ({error.strerror})") from None
    lock = FolderLock(folder)
    building = folder / _BUILDING
    try:
        if _holds_database(folder):  # made meanwhile, before we held the lock
            raise EmbevoError(
                f"{folder}: already holds an experiment (use `embevo run --resume {folder}`)"
            )
        for leftover in folder.glob(_BUILDING + "*"):  # of a start killed earlier
            leftover.unlink()
        _build_database(building, config, plans, __version__)
        os.replace(building, folder / "results.sqlite")
        _sync_folder(folder)
        return Store(folder, lock=lock)
    except BaseException:
        for leftover in folder.glob(_BUILDING + "*"):
            leftover.unlink()
        lock.release()
        if made_folder and not any(folder.iterdir()):
            folder.rmdir()
        raise


def refuse_foreign(folder: Path, option: str = "--out") -> None:
    """Refuse a folder that holds other files and no experiment: a new experiment goes into
    a new or empty folder (what a start killed in its creation window leaves counts as empty)."""
    if not folder.is_dir():
        return
    other = [p.name for p in folder.iterdir() if not _leftover(p)]
    if other:
        shown = ", ".join(sorted(other)[:3]) + (", ..." if len(other) > 3 else "")
        raise EmbevoError(
            f"{option} {folder}: holds other files ({shown}) and no experiment; give a new or"
            " empty folder"
        )


def _leftover(path: Path) -> bool:
    """What a start killed while it created the experiment may leave."""
    if path.name.startswith(_BUILDING) or path.name == "plan.json.tmp":
        return True
    return path.name == "results.sqlite" and path.is_file() and path.stat().st_size == 0


def _holds_database(folder: Path) -> bool:
    """Whether `folder` has a results database (an empty file, as a reader's `sqlite3.connect`
    leaves when it looks too early, is none: the rename replaces it)."""
    path = folder / "results.sqlite"
    return path.is_file() and path.stat().st_size > 0


def _build_database(
    path: Path, config: ExperimentConfig, plans: list[dict[str, Any]], version: str
) -> None:
    import sqlite3

    from embevo.experiment.store import create_schema, register_runs

    db = sqlite3.connect(path)
    try:
        create_schema(db, wal=False)  # WAL only once renamed: its side files follow the name
        from embevo.experiment.provenance import META_KEY, record

        meta = {"config": config.to_dict(), "embevo_version": version, META_KEY: record(config)}
        register_runs(db, meta, plans)
    finally:
        db.close()
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _sync_folder(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
