"""The validation protocol of docs/algorithms.md, section 3: hall-of-fame entries from the reference poses.

Each validated entry runs from every reference start pose of the arena for `steps` scored
steps (no recovery); its validation fitness is the mean over the poses of the summed
fitness. All entries x poses are stepped together as one batch of independent robots.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from operator import itemgetter
from typing import Any

import numpy as np

from embevo.errors import EmbevoError
from embevo.experiment import seeding
from embevo.experiment.store import Store
from embevo.parameters import BUILTIN_TASKS, PAPER_FITNESS, setting

BATCH = 4096  # robots stepped at once


def validation_fitness(
    arena,
    robot,
    genomes: np.ndarray,
    *,
    steps: int,
    sensor_noise: float = 0.0,
    motor_noise: float = 0.0,
    noise_seeds: list | None = None,
    brain: dict | None = None,
) -> np.ndarray:
    """(entries, poses) summed fitness of each genome from each of the arena's poses
    (``brain``: the BatchWorld's controller and fitness keywords, default the paper's)."""
    from embevo.sim import BatchWorld

    poses = np.array([[p.x, p.y, p.heading] for p in arena.poses], dtype=np.float64)
    n, k = len(genomes), len(poses)
    out = np.empty(n * k)
    all_genomes = np.repeat(genomes, k, axis=0)
    all_poses = np.tile(poses, (n, 1))
    for lo in range(0, n * k, BATCH):
        hi = min(lo + BATCH, n * k)
        world = BatchWorld(
            arena,
            robot,
            hi - lo,
            sensor_noise=sensor_noise,
            motor_noise=motor_noise,
            noise_seeds=None if noise_seeds is None else noise_seeds[lo:hi],
            **(brain or {}),
        )
        world.reset(all_poses[lo:hi])  # the task's world laid anew (its reset), full energy
        out[lo:hi] = world.run_slot(all_genomes[lo:hi], 0, steps)
    return out.reshape(n, k)


def validate_experiment(
    store: Store,
    *,
    top: int | None = None,
    progress: Callable[[str], None] | None = None,
    rules: bool = False,
) -> dict[str, int]:
    """Validate the best `top` entries of each algorithm (config's `validation.top` if None;
    0: all); with `rules`, also every entry the config's selection rules need, within
    resampled runs too (`embevo.experiment.selection_rules.needs`). The new rows replace every
    earlier validation, in one transaction with its description (meta `validation`), so
    that readers only ever see the current one. Returns the entries validated per algorithm."""
    from embevo.experiment import selection_rules as selection
    from embevo.experiment.provenance import experiment_arena
    from embevo.sim import get_robot

    config = store.config()
    arena, robot = experiment_arena(store, notice=_notice), get_robot(config["robot"])
    top = config["validation"]["top"] if top is None else top
    steps = config["validation"]["steps"]
    rule_list = selection.parse_selection(config["validation"]["selection"]) if rules else []
    counts, rows = {}, []
    for label in config.algorithms:
        entries = _entries_to_validate(store, label, top, selection.needs(rule_list))
        counts[label] = len(entries)
        if not entries:
            continue
        if progress:
            progress(f"validating {len(entries)} entries of {label} from {len(arena.poses)} poses")
        rows += _rows(config, arena, robot, label, entries, steps)
    covers = "rules" if rule_list else "top"
    store.replace_validation(
        rows,
        {
            "top": top,
            "steps": steps,
            "task": task_summary(config),
            "counts": counts,
            "covers": covers,
            "selection": rule_list,
            "hall_of_fame": hall_of_fame_fingerprint(store, 0 if rule_list else top),
        },
    )
    return counts


def _rows(
    config: Any, arena: Any, robot: Any, label: str, entries: list[dict[str, Any]], steps: int
) -> list[tuple[int, str, float]]:
    """(entry id, pose name, summed fitness) of each entry from each of the arena's poses,
    with the validation's noise stream of each (entry, pose index)."""
    from embevo.experiment.runner import brain as runner_brain

    genomes = np.array([e["genome"] for e in entries], dtype=np.float64)
    seeds = None  # without noise no stream is drawn from: none is made (a few us per robot)
    if config["sensor_noise"] or config["motor_noise"]:
        seeds = [
            seeding.run_sequence(config["seed"], seeding.VALIDATION_STREAM, label, e["entry_id"], p)
            for e in entries
            for p in range(len(arena.poses))
        ]
    fitness = validation_fitness(
        arena,
        robot,
        genomes,
        steps=steps,
        sensor_noise=config["sensor_noise"],
        motor_noise=config["motor_noise"],
        noise_seeds=seeds,
        brain=runner_brain(config),
    )
    names = list(arena.pose_names)
    return [
        (e["entry_id"], name, value)
        for e, values in zip(entries, fitness.tolist(), strict=True)
        for name, value in zip(names, values, strict=True)
    ]


def task_summary(config: Any) -> dict[str, Any]:
    """What an experiment's task scores, as its reports name it: the task, its fitness, and
    the range of a slot's fitness and of a validation fitness (the mean over the poses of
    `validation.steps` scored steps). A user's task is imported (as a validation does)."""
    from embevo.sim.tasks import get_task

    data = config.data if hasattr(config, "data") else config
    name = setting(data, "task")
    task = get_task(name)
    user_fitness = setting(data, "fitness") != PAPER_FITNESS
    return {
        "name": name,
        "description": task.description,
        "fitness": f"the user fitness {data['fitness']}" if user_fitness else task.fitness_name,
        "slot_range": None if user_fitness else list(task.fitness_range(data["evaluation_steps"])),
        "validation_range": None
        if user_fitness
        else list(task.fitness_range(data["validation"]["steps"])),
    }


def stored_task(store: Store) -> dict[str, Any]:
    """The task summary of the current validation, or (none yet, or a database from before
    tasks) the config's task by name, its fitness and ranges when it is a shipped one."""
    meta = store.get_meta("validation")
    if isinstance(meta, dict) and isinstance(meta.get("task"), dict):
        return meta["task"]
    data = store.config().data
    name = setting(data, "task")

    if name in BUILTIN_TASKS:
        try:
            return task_summary(data)
        except EmbevoError:  # a shipped task this version no longer has
            pass
    return {
        "name": name,
        "description": "",
        "fitness": None,
        "slot_range": None,
        "validation_range": None,
    }


def _notice(text: str) -> None:
    import sys

    print(f"embevo: {text}", file=sys.stderr)


def _entries_to_validate(
    store: Store, label: str, top: int, need: dict[str, bool]
) -> list[dict[str, Any]]:
    """The best `top` entries, and those the rules need: every entry, or each run's best
    `top` and its final champion; in the hall of fame's order."""
    if need["all"]:
        return store.hall_of_fame(label)
    if not (need["per_run_top"] or need["final"]):
        return store.hall_of_fame(label, top=top)
    every = store.hall_of_fame(label)  # read once: the best `top` are its first (a total order)
    wanted = {e["entry_id"] for e in (every[:top] if top else every)}
    if need["per_run_top"]:
        wanted |= set(store.hall_of_fame_ids_per_run(label, top=top))
    if need["final"]:
        wanted |= set(store.final_champion_ids(label))
    return [e for e in every if e["entry_id"] in wanted]


def validated_ids(store: Store, label: str, top: int) -> list[int]:
    """The ids of the entries a validation of the best `top` (0: all) covers: best score
    first (read without their genomes: a long run's hall holds hundreds of thousands)."""
    return store.hall_of_fame_ids(label, top=top)


def hall_of_fame_fingerprint(store: Store, top: int) -> dict[str, str]:
    """Per algorithm, a digest of the entries a validation of the best `top` covers: when
    the hall of fame changes (a resumed experiment ends), so does the digest."""
    import hashlib

    out = {}
    for label in store.config().algorithms:
        ids = ",".join(str(entry_id) for entry_id in validated_ids(store, label, top))
        out[label] = hashlib.sha256(ids.encode()).hexdigest()[:16]
    return out


def validation_is_current(store: Store) -> bool:
    """Whether the stored validation is of the hall of fame the database holds now."""
    meta = store.get_meta("validation")
    if not isinstance(meta, dict) or "hall_of_fame" not in meta:
        return False
    top = 0 if meta.get("covers") == "rules" else meta["top"]
    return meta["hall_of_fame"] == hall_of_fame_fingerprint(store, top)


def current_validation(store: Store, label: str) -> list[float]:
    """Validation fitness of the best `top` entries the last validation was asked for (the
    paper's selection), best first: never of entries an earlier `--top` validated, nor of
    the others a validation for the selection rules covers."""
    return [v for _, v in current_validation_rows(store, label)]


def current_validation_rows(store: Store, label: str) -> list[tuple[int, float]]:
    """(entry id, validation fitness) of `current_validation`'s entries."""
    meta = store.get_meta("validation")
    top = meta.get("top", 0) if isinstance(meta, dict) else 0
    covered = set(validated_ids(store, label, top))
    return [(entry_id, v) for entry_id, v in store.validation(label) if entry_id in covered]


def protocol(store: Store) -> dict[str, Any]:
    """The experiment's config as a dict, `validation.top` the one the current validation
    was asked for (a later `embevo validate --top K` changes what was validated)."""
    out = store.config().to_dict()
    meta = store.get_meta("validation")
    if isinstance(meta, dict) and "top" in meta:
        out["validation"] = {**out["validation"], "top": meta["top"]}
    return out


# -- named validations: elsewhere (another arena, robot or start poses) --------------------

NAMED_TABLE = "named_validation"
_NAMED_SCHEMA = (
    f"CREATE TABLE IF NOT EXISTS {NAMED_TABLE} (name TEXT NOT NULL, entry_id INTEGER NOT NULL"
    " REFERENCES hall_of_fame, pose TEXT NOT NULL, fitness REAL NOT NULL,"
    " PRIMARY KEY (name, entry_id, pose))"
)
_NAME_CHARS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_.+")


def parse_poses(text: str | None) -> int | None:
    """`random:K` -> K (None: the arena's reference poses); anything else a clear error."""
    if text is None or text == "reference":
        return None
    kind, _, count = text.partition(":")
    if kind == "random" and count.isdigit() and 1 <= int(count) <= 10_000:
        return int(count)
    raise EmbevoError(f"--poses {text}: expected random:K (K from 1 to 10000) or reference")


def random_poses(root: int, arena: Any, count: int, radius: float) -> Any:
    """`count` free start poses of `arena`, drawn from the experiment's seed streams (keyed by
    the arena's name and the count): the same experiment, arena and K give the same poses."""
    from dataclasses import replace

    from embevo.sim.arena import Pose
    from embevo.sim.radio import free_start_poses

    rng = np.random.default_rng(
        seeding.run_sequence(root, seeding.VALIDATION_POSE_STREAM, arena.name, count)
    )
    where = free_start_poses(arena, count, rng, radius)
    poses = [Pose(float(x), float(y), float(h)) for x, y, h in where]
    return replace(arena, poses=poses, pose_names=[f"random-{k}" for k in range(count)])


def validate_elsewhere(
    store: Store,
    *,
    arena_name: str | None = None,
    robot_name: str | None = None,
    poses: str | None = None,
    name: str | None = None,
    top: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> tuple[str, dict[str, int]]:
    """A named validation of the paper's entries (the best `top` of each hall of fame) in
    another arena (a shipped name or a file; default the experiment's stored copy), with
    another robot preset, or from `random:K` free poses. It is kept beside the paper's
    validation, which it never changes; validating again under the same name replaces it.
    Returns its name and the entries validated per algorithm."""
    from embevo.experiment.provenance import experiment_arena
    from embevo.sim import get_robot, load_arena

    config = store.config()
    arena = load_arena(arena_name) if arena_name else experiment_arena(store, notice=_notice)
    robot = get_robot(robot_name or config["robot"])
    count = parse_poses(poses)
    if robot_name and robot_name != config["robot"]:
        from embevo.experiment.algorithms import genome_length

        want, have = genome_length({**config.data, "robot": robot_name}), genome_length(config.data)
        if want != have:
            raise EmbevoError(
                f"--robot {robot_name}: its controller has {want} weights, the evolved genomes "
                f"{have} (robot {config['robot']!r} has other sensors)"
            )
    if count is not None:
        arena = random_poses(config["seed"], arena, count, robot.radius)
    name = name or "-".join(
        [arena.name if arena_name else config["arena"]]
        + ([robot.name] if robot_name else [])
        + ([f"random{count}"] if count is not None else [])
    )
    if not name or not set(name) <= _NAME_CHARS or len(name) > 64:
        raise EmbevoError(
            f"--name {name!r}: expected up to 64 letters, digits or - _ . + (no spaces)"
        )
    meta = store.get_meta("validation")
    top = (meta.get("top") if isinstance(meta, dict) else None) if top is None else top
    top = config["validation"]["top"] if top is None else top
    steps = config["validation"]["steps"]
    counts, rows = {}, []
    for label in config.algorithms:
        entries = store.hall_of_fame(label, top=top)
        counts[label] = len(entries)
        if entries and progress:
            progress(f"validating {len(entries)} entries of {label} from {len(arena.poses)} poses")
        if entries:
            rows += _rows(config, arena, robot, label, entries, steps)
    description = {
        "arena": arena.name,
        "arena_given": arena_name,
        "arena_file": _arena_file(arena_name),
        "robot": robot_name or config["robot"],
        "poses": poses or "reference",
        "pose_count": len(arena.poses),
        "top": top,
        "steps": steps,
        "counts": counts,
        "hall_of_fame": hall_of_fame_fingerprint(store, top),
    }
    with store.db:
        store.db.execute(_NAMED_SCHEMA)  # an older database gains the table here
        store.db.execute(f"DELETE FROM {NAMED_TABLE} WHERE name = ?", (name,))
        rows.sort(key=itemgetter(0))  # by entry id, as `Store.replace_validation`
        store.insert_rows(f"INSERT INTO {NAMED_TABLE}", 4, [(name, *row) for row in rows])
        store.db.execute(
            "INSERT OR REPLACE INTO meta VALUES (?, ?)",
            (f"validation:{name}", json.dumps(description)),
        )
    return name, counts


def _arena_file(name: str | None) -> dict[str, Any] | None:
    """Which arena a named validation ran in: its file's path and digest (None for the
    experiment's stored copy; the path None for a shipped arena)."""
    import hashlib

    from embevo.experiment.provenance import _arena_source

    if name is None:
        return None
    path, content, _ = _arena_source(name)
    return {"path": path, "sha256": hashlib.sha256(content.encode("utf-8")).hexdigest()}


def named_validations(store: Store) -> dict[str, dict[str, Any]]:
    """Each named validation's description, by name ({} for a database from before them)."""
    rows = store.db.execute(
        "SELECT key, value FROM meta WHERE key LIKE 'validation:%' ORDER BY key"
    ).fetchall()
    return {key.partition(":")[2]: json.loads(value) for key, value in rows}


def named_validation(store: Store, name: str, label: str) -> list[tuple[int, float]]:
    """(entry id, mean fitness over the poses) of `label`'s entries in the named
    validation, best first (empty when the database has none)."""
    tables = {r[0] for r in store.db.execute("SELECT name FROM sqlite_master")}
    if NAMED_TABLE not in tables:
        return []
    return store.db.execute(
        f"SELECT v.entry_id, AVG(v.fitness) FROM {NAMED_TABLE} v JOIN hall_of_fame h"
        " USING (entry_id) JOIN runs r USING (run_id) WHERE v.name = ? AND r.algorithm = ?"
        " GROUP BY v.entry_id ORDER BY AVG(v.fitness) DESC",
        (name, label),
    ).fetchall()
