"""Checks before an experiment writes anything: will its runs fit in memory and on disk?

`embevo run` (and every other way of starting an experiment) calls `check_resources`
before it makes a folder, so that an experiment that cannot fit is refused at once,
saying how much it would need, instead of failing after a minute of swapping or a
filled disk. The estimates come from measured sizes (see the constants): lower bounds,
but for the walls' grid, whose estimate is at most about 1.6 times its measured peak.
"""

from __future__ import annotations

import os
import shutil
from functools import lru_cache
from pathlib import Path
from typing import Any

from embevo.errors import EmbevoError

SLOT_ROW_BYTES = 64  # measured: the slots table holds 64 bytes per slot
LINEAGE_ROW_BYTES = 24  # a swarm also records each slot's lineage
# Building the walls' grid (measured with tracemalloc on arenas from the maze to 536,518
# walls): each (cell, item) pair tested at once, each pair kept, and each cell.
GRID_TESTED_PAIR_BYTES = 200
GRID_KEPT_PAIR_BYTES = 40
GRID_CELL_BYTES = 40
RUN_BASE_BYTES = 20_000  # a run's algorithm, state and checkpoint, kept while it runs
ARRAY_OVERHEAD = 64  # an array('d') object besides its doubles
HELD_ROW_BYTES = 200  # a slot's row (a tuple of 8) held in memory until its chunk is saved
# Time (docs/sim.md): a robot-step of the paper's robot in the maze takes about 200 ns on
# one core, a slot's ask and tell some 20 us; a plan beyond an hour says how long it takes.
STEP_SECONDS = 200e-9
SLOT_SECONDS = 20e-6
LONG_PLAN_SECONDS = 3600


def physical_memory() -> int:
    """The machine's memory in bytes (0 when the system does not say)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 0


def free_disk(folder: Path) -> int:
    """Free bytes on the file system that `folder` is (or will be) on."""
    path = Path(os.path.abspath(folder))
    while not path.exists() and path != path.parent:
        path = path.parent
    try:
        return shutil.disk_usage(path).free
    except OSError:
        return 0


@lru_cache(maxsize=16)
def grid_bytes(arena: Any, robot: Any) -> int:
    """Peak memory of building the simulator's walls' grid for `arena`
    (BatchWorld._build_grid), from what the build handles (`embevo.sim.world.grid_pairs`).
    An upper estimate: between 1.05 and 1.6 times the measured peak on the arenas measured,
    because the pairs kept are bounded from above."""
    from embevo.sim.world import grid_pairs

    cells, tested, kept = grid_pairs(arena, robot)
    return tested * GRID_TESTED_PAIR_BYTES + kept * GRID_KEPT_PAIR_BYTES + cells * GRID_CELL_BYTES


def run_bytes(spec: dict[str, Any], n_genes: int) -> int:
    """Memory that one run of the algorithm `spec` holds from its start."""
    genome = n_genes * 8 + ARRAY_OVERHEAD
    kept = 0
    if spec["type"] in ("online", "restart") and spec.get("hall_of_fame_size"):
        kept += (spec["hall_of_fame_size"] + 1) * genome  # made at the start, reused
    if spec["type"] == "mu-plus-one":
        kept += spec.get("mu", 5) * genome * 2
    return RUN_BASE_BYTES + kept


def _size(n: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= scale:
            return f"{n / scale:,.1f} {unit}"
    return f"{n / 1e3:,.0f} KB"


def disk_bytes(config: Any) -> int:
    """The disk an experiment's slot rows take at least (its database holds more)."""
    per_slot = SLOT_ROW_BYTES + (LINEAGE_ROW_BYTES if config["robots"] > 1 else 0)
    return robot_runs(config) * config["slots"] * per_slot


def robot_runs(config: Any) -> int:
    return config["runs"] * config["robots"] * len(config.algorithms)


def compute_seconds(config: Any) -> float:
    """An estimate of the CPU time of an experiment's runs on one core (its validation
    aside): every robot-slot's steps at STEP_SECONDS each, plus SLOT_SECONDS."""
    steps = config["recovery_steps"] + config["evaluation_steps"]
    return robot_runs(config) * config["slots"] * (steps * STEP_SECONDS + SLOT_SECONDS)


def duration(seconds: float) -> str:
    """`seconds` in words: '3.2 hours', '12 days'."""
    for unit, scale in (("years", 365 * 86400), ("days", 86400), ("hours", 3600)):
        if seconds >= scale:
            return f"{seconds / scale:,.1f} {unit}"
    return f"{seconds / 60:,.0f} minutes"


def estimate_note(seconds: float, jobs: int, what: str) -> str | None:
    """The line a plan of more than an hour prints (None for a shorter one)."""
    if seconds / max(1, jobs) <= LONG_PLAN_SECONDS:
        return None
    return (
        f"{what} is about {duration(seconds)} of computing on one core (estimated at"
        f" {STEP_SECONDS * 1e9:.0f} ns per robot-step), about {duration(seconds / jobs)} with"
        f" --jobs {jobs}"
    )


def check_resources(config: Any, folder: Path) -> None:
    """Refuse (an EmbevoError) an experiment whose runs cannot fit in this machine's memory
    or on the disk of `folder`; nothing is written."""
    from embevo.experiment.chunks import arena_and_robot

    arena, robot = arena_and_robot(config["arena"], config["robot"])
    memory = physical_memory()
    grid = grid_bytes(arena, robot)
    if memory and grid > memory:
        raise EmbevoError(
            f"config key 'arena': the simulator would need about {_size(grid)} of memory for"
            f" the wall grid of arena '{arena.name}' ({arena.n_walls:,} walls), more than"
            f" this machine's {_size(memory)}; use an arena with fewer walls"
        )
    robots = config["runs"] * config["robots"]
    from embevo.experiment.algorithms import genome_length

    genes = genome_length(config.data)  # the controller's weights for this robot
    runs = sum(robots * run_bytes(spec, genes) for spec in config.algorithms.values())
    # A chunk's slot rows are held until the chunk is saved (all runs in one task at worst).
    held = robots * len(config.algorithms) * min(config["checkpoint_every"], config["slots"])
    runs += held * HELD_ROW_BYTES
    if memory and runs + grid > memory:
        raise EmbevoError(
            f"config keys 'runs', 'robots', 'checkpoint_every', 'hall_of_fame_size', 'mu': the"
            f" runs would hold about {_size(runs + grid)} of memory, more than this machine's"
            f" {_size(memory)}"
        )
    disk = disk_bytes(config)
    free = free_disk(folder)
    if disk > free:
        raise EmbevoError(
            f"config keys 'slots', 'runs': {robots * len(config.algorithms):,} runs x"
            f" {config['slots']:,} slots need at least {_size(disk)} of disk for their slot"
            f" rows, more than the {_size(free)} free at {folder}"
        )


def check_out_path(path: str | Path, option: str = "--out") -> None:
    """Refuse (an EmbevoError) an output path that cannot be made: a name longer than file
    systems allow, a parent that is a file, a folder this user may not write in."""
    text = str(path)
    shown = text if len(text) <= 80 else text[:60] + f"... ({len(text)} characters)"
    try:
        for part in Path(text).parts:
            if len(os.fsencode(part)) > 255:
                raise EmbevoError(
                    f"{option} {shown}: a name of {len(os.fsencode(part))} bytes, longer than"
                    " the 255 that file systems allow"
                )
        target = Path(os.path.abspath(text))
        ancestor = target
        while not ancestor.exists() and ancestor != ancestor.parent:
            ancestor = ancestor.parent
        if ancestor != target and not ancestor.is_dir():
            raise EmbevoError(f"{option} {shown}: {ancestor} is a file, not a folder")
        folder = ancestor if ancestor.is_dir() else ancestor.parent
        if not os.access(folder, os.W_OK | os.X_OK):
            raise EmbevoError(f"{option} {shown}: this user may not write in {folder}")
    except OSError as error:
        raise EmbevoError(f"{option} {shown}: not a usable path ({error.strerror})") from None
