"""The validation protocol of docs/algorithms.md, section 3: hall-of-fame entries from the reference poses.

Each validated entry runs from every reference start pose of the arena for `steps` scored
steps (no recovery); its validation fitness is the mean over the poses of the summed
fitness. All entries x poses are stepped together as one batch of independent robots.
"""

from __future__ import annotations

from collections.abc import Callable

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
    store: Store, *, top: int | None = None, progress: Callable[[str], None] | None = None
) -> dict[str, int]:
    """Validate the best `top` entries of each algorithm (config's `validation.top` if None; 0: all)."""
    from embevo.experiment.runner import arena_and_robot
    from embevo.experiment.runner import brain as runner_brain

    config = store.config()
    arena, robot = arena_and_robot(config["arena"], config["robot"])
    top = config["validation"]["top"] if top is None else top
    steps = config["validation"]["steps"]
    counts = {}
    for label in config.algorithms:
        entries = store.hall_of_fame(label, top=top)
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
        rows = [
            (e["entry_id"], name, float(fitness[i, j]))
            for i, e in enumerate(entries)
            for j, name in enumerate(arena.pose_names)
        ]
        store.save_validation(rows)
    store.set_meta(
        "validation",
        {
            "top": top,
            "steps": steps,
            "counts": counts,
            "hall_of_fame": hall_of_fame_fingerprint(store, top),
        },
    )
    return counts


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
    return meta["hall_of_fame"] == hall_of_fame_fingerprint(store, meta["top"])


def current_validation(store: Store, label: str) -> list[float]:
    """Validation fitness of the entries the last validation covered, best first: never of
    entries an earlier, larger `--top` validated."""
    meta = store.get_meta("validation")
    top = meta.get("top", 0) if isinstance(meta, dict) else 0
    covered = set(validated_ids(store, label, top))
    return [v for entry_id, v in store.validation(label) if entry_id in covered]
