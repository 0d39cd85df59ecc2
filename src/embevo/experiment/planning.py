"""Planning an experiment's runs (seeds, start poses, initial states) and, on a resume,
where each unfinished run stands; then the runs dealt out into groups for the workers."""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from embevo.errors import EmbevoError
from embevo.experiment import algorithms, seeding
from embevo.experiment.chunks import (
    RunChunk,
    algorithm_state,
    arena_and_robot,
    make_algorithm,
    rebuild_algorithm,
)
from embevo.experiment.config import ExperimentConfig
from embevo.experiment.store import Store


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
    the number of runs, whatever their length. A checkpoint whose algorithm parameters are
    not the config's is refused: the config is the one source of the run's parameters."""
    config = store.config()
    expected: dict[str, dict[str, Any]] = {}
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
            label = run["algorithm"]
            if label not in expected:
                expected[label] = _parameters(fresh_state(config, label))
            _same_parameters(config, label, run["run_index"], state["algorithm"], expected[label])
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


def fresh_state(config: ExperimentConfig, label: str) -> dict[str, Any]:
    """The algorithm state a new run of `label` starts from (its first run's), as JSON has it."""
    algo = make_algorithm(config, label, 0, algorithms.genome_length(config.data))
    return json.loads(json.dumps(algorithm_state(algo)))


def _parameters(state: Any) -> dict[str, Any]:
    """What of an algorithm state the config decides, whatever the run: its algorithm, type,
    genome length and parameters (the seed apart, one per run)."""
    out = {k: state[k] for k in ("algorithm", "type", "n_genes") if k in state}
    params = state.get("params")
    if isinstance(params, dict):
        out["params"] = {k: v for k, v in params.items() if k != "seed"}
    return out


def _same_parameters(
    config: ExperimentConfig, label: str, run_index: int, state: Any, expected: dict[str, Any]
) -> None:
    """Refuse (a ValueError saying which key) a checkpoint's state that the config did not make."""
    found = _parameters(state)
    for key in sorted(set(expected) | set(found)):
        want, got = expected.get(key), found.get(key)
        if key == "params" and isinstance(want, dict) and isinstance(got, dict):
            names = sorted(k for k in set(want) | set(got) if want.get(k) != got.get(k))
            if names:
                shown = ", ".join(f"{n} {got.get(n)!r} (config: {want.get(n)!r})" for n in names)
                raise ValueError(
                    f"its checkpoint's parameters differ from the config's [algorithms.{label}]:"
                    f" {shown}"
                )
        elif want != got:
            raise ValueError(
                f"its checkpoint's {key} {got!r} differs from the config's [algorithms.{label}]"
                f" ({want!r})"
            )
    params = state.get("params") if isinstance(state.get("params"), dict) else state
    seed = seeding.algorithm_seed(config["seed"], label, run_index)
    if "seed" in params and params["seed"] != seed:
        raise ValueError(
            f"its checkpoint's seed {params['seed']!r} is not the one the config's seed gives"
            f" run {run_index} of {label!r} ({seed})"
        )


def groups(chunks: list[RunChunk], jobs: int) -> list[list[RunChunk]]:
    """Split runs at the same slot into about `jobs` groups of similar size; a swarm's
    robots always stay together (they share an arena)."""
    units: dict[tuple, list[RunChunk]] = {}
    for c in chunks:
        key = (c.slot, c.label, c.swarm) if c.swarm is not None else (c.slot, c.run_id)
        units.setdefault(key, []).append(c)
    by_slot: dict[int, list[list[RunChunk]]] = {}
    for key, unit in units.items():
        by_slot.setdefault(key[0], []).append(unit)
    out = []
    for same in by_slot.values():
        n = max(1, min(jobs, len(same)))
        for i in range(n):
            out.append([c for unit in same[i::n] for c in unit])
    return out


def shares(groups: list[list[RunChunk]], jobs: int) -> list[list[list[RunChunk]]]:
    """The groups dealt out to at most `jobs` workers."""
    shares = [groups[i::jobs] for i in range(jobs)]
    return [s for s in shares if s]
