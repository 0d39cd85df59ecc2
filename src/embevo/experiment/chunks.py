"""The pieces of a run that a batch is made of: where a run stands (`RunChunk`), what one
chunk of it changed (`ChunkResult`), and how a run's algorithm and world are (re)built from
a checkpoint and its results taken after a chunk.

A chunk returns the new slot rows, the hall-of-fame entries closed in it (taken out of the
live algorithm with its public `take_closed()`, so that an unbounded hall of fame lives in
the database, not in memory) and the small live state.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from embevo.errors import EmbevoError
from embevo.experiment import algorithms, seeding
from embevo.experiment.config import EXPERIMENT_ALGORITHM_KEYS, ExperimentConfig
from embevo.experiment.schema import ClosedEntry
from embevo.parameters import PAPER_FITNESS, setting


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
    # the state and pose are this result's own (made for it; no live algorithm or world
    # holds a part of them), so the store may encode them later, at its commit
    own_state: bool = False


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


def _entries(entries: Any) -> list[ClosedEntry]:
    return [(e.score, e.evaluations, e.adopted_at, e.ended_by, list(e.genome)) for e in entries]


def take_closed(algo: Any) -> list[ClosedEntry]:
    """The closed hall-of-fame entries taken out of a live algorithm (its `take_closed()`,
    `embevo.contract.Algorithm`), in the order they closed.

    The algorithms never read their closed entries to decide anything, so a run goes on
    exactly the same without them; the database keeps them (and keeps a bounded hall's best
    K at the run's end, the same K the algorithm would have kept). An algorithm without
    `take_closed` keeps its whole hall of fame until `final_entries`. A run of the compiled
    twin gives them as rows already (`take_closed_rows`, its genomes stored as bytes)."""
    rows = getattr(algo, "take_closed_rows", None)
    if rows is not None:
        return rows()
    take = getattr(algo, "take_closed", None)
    return [] if take is None else _entries(take())


def final_entries(algo: Any) -> list[ClosedEntry]:
    """After `finish()`: every entry not yet taken (its whole hall of fame for an algorithm
    without `take_closed`)."""
    if getattr(algo, "take_closed", None) is not None:
        return take_closed(algo)
    return _entries(algo.hall_of_fame)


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
    """The BatchWorld keywords of a config's controller, fitness and task (older databases
    hold none of these keys: the paper's perceptron and fitness, the task 'avoid'). The
    paper's fitness is given as None, so that the task's reward scores (for 'avoid', the
    same fitness)."""
    data = config.data if isinstance(config, ExperimentConfig) else config
    fitness = setting(data, "fitness")
    return {
        "controller": setting(data, "controller"),
        "hidden": data.get("hidden") or None,
        "fitness": None if fitness == PAPER_FITNESS else fitness,
        "task": setting(data, "task"),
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
            # a row per robot, or (a swarm's shared arena: its items) the rows of all,
            # which every robot's checkpoint holds alike: taken from the first
            whole = key in state and len(state[key]) != len(chunks)
            shape = state.get(key, state["poses"])[() if whole else i].shape
            if key not in state or np.shape(value) != shape:
                raise EmbevoError(
                    f"run {chunk.run_id}: its checkpoint's world state {key!r} is not one of"
                    f" {sorted(state)} with the shape {shape}"
                )
            if not whole:
                state[key][i] = value
            elif i == 0:
                state[key][...] = value
    world.set_state(state)
    return world


def robot_state(world_state: dict[str, np.ndarray], i: int) -> dict[str, Any]:
    """Robot `i`'s part of a world state, as JSON-able plain data."""
    return {key: value[i].tolist() for key, value in world_state.items()}


def chunk_span(config: ExperimentConfig, start: int) -> tuple[int, int]:
    """The slots [start, end) of the checkpoint interval that begins at `start`."""
    return start, min(start + config["checkpoint_every"], config["slots"])


def finish_chunk(
    chunk: RunChunk,
    algo: Any,
    rows: list[tuple],
    end: int,
    finished: bool,
    extra_state: dict[str, Any],
    pose: list[float],
    lineage_rows: list[tuple[int, int, int]] | None = None,
    own_state: bool = False,
) -> ChunkResult:
    """A run's chunk result: its closed entries drained, its small live state taken
    (`own_state`: see `ChunkResult`)."""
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
        own_state,
    )
