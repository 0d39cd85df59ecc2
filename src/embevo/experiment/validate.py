"""The validation protocol of docs/algorithms.md, section 3: hall-of-fame entries from the reference poses.

Each validated entry runs from every reference start pose of the arena for `steps` scored
steps (no recovery); its validation fitness is the mean over the poses of the summed
fitness. All entries x poses are stepped together as one batch of independent robots.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from embevo.experiment import seeding
from embevo.experiment.store import Store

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
        world.reset(all_poses[lo:hi])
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
    resampled runs too (`embevo.analysis.selection.needs`). The new rows replace every
    earlier validation, in one transaction with its description (meta `validation`), so
    that readers only ever see the current one. Returns the entries validated per algorithm."""
    from embevo.analysis import selection
    from embevo.experiment.chunks import brain as runner_brain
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
        genomes = np.array([e["genome"] for e in entries], dtype=np.float64)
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
        rows += [
            (e["entry_id"], name, float(fitness[i, j]))
            for i, e in enumerate(entries)
            for j, name in enumerate(arena.pose_names)
        ]
    covers = "rules" if rule_list else "top"
    store.replace_validation(
        rows,
        {
            "top": top,
            "steps": steps,
            "counts": counts,
            "covers": covers,
            "selection": rule_list,
            "hall_of_fame": hall_of_fame_fingerprint(store, 0 if rule_list else top),
        },
    )
    return counts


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
    entries = store.hall_of_fame(label, top=top)
    if not (need["per_run_top"] or need["final"]):
        return entries
    wanted = {e["entry_id"] for e in entries}
    if need["per_run_top"]:
        wanted |= set(store.hall_of_fame_ids_per_run(label, top=top))
    if need["final"]:
        wanted |= set(store.final_champion_ids(label))
    return [e for e in store.hall_of_fame(label) if e["entry_id"] in wanted]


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
