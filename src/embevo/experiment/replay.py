"""What `embevo replay` shows: evolved controllers run again in the simulator, step by step.

`replay_of` picks the genome(s) of an experiment (a hall-of-fame entry, the champion a run
had at a slot, or the K-th best validated entry) and the start pose(s), then runs them
through `BatchWorld.run_slot_part` one step at a time: the validation's own simulator
path (`run_slot` in pieces ends bit-identical to one call), so the poses are the
simulator's and, from a reference pose of the experiment's arena, the final fitness is
the validation's for that pose (the same noise streams). Every step is scored, as in a
validation. In a swarm experiment every robot of the swarm is replayed, sharing the arena.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from embevo.errors import EmbevoError
from embevo.experiment import seeding
from embevo.experiment.store import Store
from embevo.parameters import PAPER_FITNESS, setting

MAX_STEPS = 100_000  # a replay's frames are held in memory and drawn


@dataclass(frozen=True)
class Replay:
    """A replay's frames: frame k is the world after k steps (frame 0: the start)."""

    arena: Any
    robot: Any
    poses: np.ndarray  # (robots, steps + 1, 3): x, y (m), heading (rad)
    fitness: np.ndarray  # (robots, steps + 1): the fitness summed so far
    rays: np.ndarray  # (robots, steps + 1, sensors, 2, 2): each ray's start and hit
    names: list[str]  # a label per robot
    title: str
    max_fitness: float | None  # per step (None: a fitness of the user's, bound unknown)
    dt: float  # seconds per step


@dataclass(frozen=True)
class Choice:
    """The genomes to replay and where they came from."""

    label: str  # the algorithm
    entries: list[dict[str, Any]]  # hall-of-fame rows: entry_id, run_id, genome, ...
    what: str  # for the title


def _entry(store: Store, entry_id: int) -> dict[str, Any] | None:
    row = store.db.execute(
        "SELECT h.entry_id, h.run_id, r.algorithm, h.score, h.adopted_at, h.genome"
        " FROM hall_of_fame h JOIN runs r USING (run_id) WHERE h.entry_id = ?",
        (entry_id,),
    ).fetchone()
    return None if row is None else _entry_dict(store, row)


def _entry_dict(store: Store, row: tuple) -> dict[str, Any]:
    keys = ("entry_id", "run_id", "algorithm", "score", "adopted_at", "genome")
    entry = dict(zip(keys, row, strict=True))
    entry["genome"] = store.genome(entry["genome"], entry["entry_id"])
    return entry


def _run(store: Store, run_id: int) -> dict[str, Any]:
    for run in store.runs():
        if run["run_id"] == run_id:
            return run
    raise EmbevoError(
        f"{store.path}: no run {run_id} (its runs are 1 to {len(store.runs())}: "
        "the run_id of `embevo export`'s runs table)"
    )


def champion_at(store: Store, run_id: int, slot: int | None) -> dict[str, Any]:
    """The hall-of-fame entry of the champion run `run_id` had at `slot` (None: its last
    slot): the reign crowned last at or before it."""
    run = _run(store, run_id)
    if run["slots_done"] == 0:
        raise EmbevoError(f"run {run_id}: has run no slot yet")
    last = run["slots_done"] - 1
    if slot is None:
        slot = last
    if not 0 <= slot <= last:
        raise EmbevoError(f"--slot {slot}: run {run_id} has slots 0 to {last}")
    row = store.db.execute(
        "SELECT MAX(slot) FROM slots WHERE run_id = ? AND slot <= ?"
        " AND event IN ('initial', 'adopted')",
        (run_id, slot),
    ).fetchone()
    if row[0] is None:
        raise EmbevoError(f"run {run_id}: no champion at slot {slot} (mEDEA has none)")
    crowned = int(row[0])
    found = store.db.execute(
        "SELECT h.entry_id, h.run_id, r.algorithm, h.score, h.adopted_at, h.genome"
        " FROM hall_of_fame h JOIN runs r USING (run_id) WHERE h.run_id = ? AND h.adopted_at = ?",
        (run_id, crowned),
    ).fetchone()
    if found is None:
        raise EmbevoError(
            f"run {run_id}: the champion it had at slot {slot} (crowned at slot {crowned}) is"
            " not in the hall of fame (it keeps each run's best `hall_of_fame_size`, once"
            " every run has ended); give --entry ID of one that is"
        )
    return _entry_dict(store, found)


def best_validated(store: Store, rank: int) -> dict[str, Any]:
    """The entry with the `rank`-th best validation fitness (1: the best) of any algorithm."""
    from embevo.experiment.validate import validated_ids

    meta = store.get_meta("validation")
    top = meta.get("top", 0) if isinstance(meta, dict) else 0
    ranked = []
    for label in store.config().algorithms:
        means = dict(store.validation(label))
        covered = set(validated_ids(store, label, top)) if means else set()  # the last validation's
        ranked += [(v, entry_id) for entry_id, v in means.items() if entry_id in covered]
    if not ranked:
        raise EmbevoError(
            f"{store.folder}: not validated yet (embevo validate {store.folder}); or give --entry ID"
        )
    ranked.sort(key=lambda t: (-t[0], t[1]))
    if not 1 <= rank <= len(ranked):
        raise EmbevoError(f"--best {rank}: expected 1 to {len(ranked)} (the validated entries)")
    entry = _entry(store, ranked[rank - 1][1])
    assert entry is not None
    return entry


def choose(
    store: Store, *, entry: int | None = None, run: int | None = None, slot: int | None = None,
    best: int | None = None,
) -> Choice:  # fmt: skip
    """The genome(s) of `--entry`, `--run [--slot]` or `--best` (exactly one is given);
    in a swarm experiment, one per robot of the chosen one's swarm."""
    if sum(x is not None for x in (entry, run, best)) != 1:
        raise EmbevoError("give one of --entry ID, --run R [--slot S] or --best K")
    if slot is not None and run is None:
        raise EmbevoError("--slot S goes with --run R")
    if entry is not None:
        chosen = _entry(store, entry)
        if chosen is None:
            raise EmbevoError(f"--entry {entry}: no such hall-of-fame entry in {store.path}")
        what = f"entry {entry} (run {chosen['run_id']}, crowned at slot {chosen['adopted_at']})"
    elif best is not None:
        chosen = best_validated(store, best)
        what = f"best validated #{best}: entry {chosen['entry_id']}"
    else:
        chosen = champion_at(store, int(run), slot)
        at = "its last slot" if slot is None else f"slot {slot}"
        what = f"run {run}'s champion at {at}: entry {chosen['entry_id']}"
    label = chosen["algorithm"]
    config = store.config()
    if config["robots"] == 1:
        return Choice(label, [chosen], what)
    swarm = _run(store, chosen["run_id"])["swarm"]
    robots = [r for r in store.runs() if r["algorithm"] == label and r["swarm"] == swarm]
    if run is not None:  # each robot of the swarm with the champion it had at that slot
        at = None if slot is None else slot
        entries, missing = [], 0
        for r in robots:
            try:
                entries.append(champion_at(store, r["run_id"], at))
            except EmbevoError:  # none kept for that robot: it runs the chosen one's, and
                entries.append(chosen)  # the title says how many do
                missing += 1
        note = f" ({missing} without one kept run run {run}'s)" if missing else ""
        return Choice(label, entries, f"swarm {swarm}: {what}, each robot its champion{note}")
    return Choice(label, [chosen] * len(robots), f"swarm {swarm}, every robot: {what}")


def parse_start(text: str) -> tuple[float, float, float]:
    """`--start X,Y,HEADING` (metres, degrees as in arena files) as (x, y, radians)."""
    parts = text.split(",")
    try:
        x, y, heading = (float(p) for p in parts)
    except ValueError:
        raise EmbevoError(
            f"--start {text!r}: expected X,Y,HEADING (metres, degrees), e.g. 0.3,1.0,90"
        ) from None
    if not all(math.isfinite(v) for v in (x, y, heading)):
        raise EmbevoError(f"--start {text!r}: expected finite numbers")
    return x, y, math.radians(heading)


def replay_of(
    store: Store,
    choice: Choice,
    *,
    pose: str | None = None,
    start: tuple[float, float, float] | None = None,
    arena_name: str | None = None,
    steps: int | None = None,
) -> Replay:
    """Run the chosen genomes from their start poses for `steps` (default: the validation's)."""
    from embevo.experiment.chunks import arena_and_robot, brain
    from embevo.sim import BatchWorld
    from embevo.sim.render import ray_segments

    config = store.config()
    arena, robot = arena_and_robot(arena_name or config["arena"], config["robot"])
    steps = config["validation"]["steps"] if steps is None else steps
    if not 1 <= steps <= MAX_STEPS:
        raise EmbevoError(f"--steps {steps}: expected 1 to {MAX_STEPS:,}")
    n = len(choice.entries)
    where, seeds = _starts(store, config, choice, arena, robot, pose, start, arena_name)
    world = BatchWorld(
        arena,
        robot,
        n,
        shared=n > 1,
        sensor_noise=config["sensor_noise"],
        motor_noise=config["motor_noise"],
        noise_seeds=seeds,
        **brain(config),
    )
    world.reset(where)
    genomes = np.array([e["genome"] for e in choice.entries], dtype=np.float64)
    poses = np.empty((n, steps + 1, 3))
    fitness = np.zeros((n, steps + 1))
    poses[:, 0] = world.poses
    for k in range(steps):  # one step at a time: the validation's slot, in pieces
        fitness[:, k + 1], part = world.run_slot_part(
            genomes, 0, k, k + 1, fitness[:, k], trajectory=True
        )
        poses[:, k + 1] = part[:, -1]
    rays = np.stack(
        [ray_segments(arena, robot, poses[:, k], shared=n > 1) for k in range(steps + 1)], axis=1
    )
    names = [f"entry {e['entry_id']}" for e in choice.entries] if n == 1 else [
        f"robot {k}" for k in range(n)
    ]  # fmt: skip
    default_fitness = setting(config.data, "fitness") == PAPER_FITNESS
    place = f"pose {pose}" if pose is not None else ("start pose" if start else "")
    title = f"{config['name']}: {choice.label}, {choice.what}; {arena.name}" + (
        f", {place}" if place else ""
    )
    return Replay(
        arena=arena,
        robot=robot,
        poses=poses,
        fitness=fitness,
        rays=rays,
        names=names,
        title=title,
        max_fitness=1.0 if default_fitness else None,
        dt=float(robot.dt),
    )


def _starts(
    store: Store,
    config: Any,
    choice: Choice,
    arena: Any,
    robot: Any,
    pose: str | None,
    start: tuple[float, float, float] | None,
    arena_name: str | None,
) -> tuple[np.ndarray, list[np.random.SeedSequence]]:
    """The start poses and noise streams: one robot from a reference pose (the
    validation's stream for that entry and pose) or `--start`; a swarm from its runs'
    start poses (in another arena: free poses drawn from the root seed), each robot with
    its run's noise stream."""
    label = choice.label
    if len(choice.entries) > 1:
        if pose is not None or start is not None:
            raise EmbevoError(
                "a swarm replays from its runs' start poses: give no --pose or --start"
            )
        swarm = _run(store, choice.entries[0]["run_id"])["swarm"]
        robots = [r for r in store.runs() if r["algorithm"] == label and r["swarm"] == swarm]
        if arena_name is None:
            where = np.array([[r["start_x"], r["start_y"], r["start_heading"]] for r in robots])
        else:
            from embevo.sim.radio import free_start_poses

            rng = np.random.default_rng(config["seed"])
            where = free_start_poses(arena, len(robots), rng, robot.radius)
        seeds = [seeding.noise_sequence(config["seed"], label, r["run_index"]) for r in robots]
        return np.asarray(where, dtype=np.float64), seeds
    entry = choice.entries[0]
    if pose is not None and start is not None:
        raise EmbevoError("give --pose N or --start X,Y,HEADING, not both")
    if start is not None:
        index = len(arena.poses)  # a stream no validation uses
        where = np.array([start])
    else:
        names = arena.pose_names
        name = names[0] if pose is None else pose
        if name not in names:
            raise EmbevoError(
                f"--pose {name}: arena {arena.name!r} has the poses {', '.join(names)}"
            )
        index = names.index(name)
        p = arena.poses[index]
        where = np.array([[p.x, p.y, p.heading]])
    seed = seeding.run_sequence(
        config["seed"], seeding.VALIDATION_STREAM, label, entry["entry_id"], index
    )
    return where, [seed]
