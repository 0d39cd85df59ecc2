"""Running a set of experiments (`embevo reproduce`, `embevo sweep`) to their summaries,
with the progress of cells and slots on a terminal."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from embevo.analysis.summary import summarise
from embevo.cli.progress import SetProgress
from embevo.experiment.lock import FolderLock
from embevo.experiment.sweep import Summarise, Task, run_tasks, tasks_of


def run_set(
    folder: Path,
    plan: dict[str, Any],
    *,
    jobs: int,
    backend: str,
    quiet: bool,
    summarise: Summarise = summarise,
    on_ended: Callable[[Task], None] | None = None,
    pool: ProcessPoolExecutor | None = None,
) -> None:
    """Run every experiment of the plan in `folder` to its summary, showing the progress
    of cells (a cell ends with its last seed) and of slots. The set's folder is locked
    meanwhile: a second `--resume` is refused, naming the command that goes on.
    `on_ended(task)` hears of each experiment as it ends (or as found ended), in this
    process, while the workers go on with the others. `pool`: workers already started
    (`sweep.start_pool(jobs)`), shut down once the experiments are done."""
    try:
        lock = FolderLock(folder, resume=f"embevo {plan['kind']} --resume {folder}")
    except BaseException:
        if pool is not None:
            pool.shutdown(wait=False, cancel_futures=True)
        raise
    try:
        _run_set(
            folder,
            plan,
            summarise,
            jobs=jobs,
            backend=backend,
            quiet=quiet,
            on_ended=on_ended,
            pool=pool,
        )
    finally:
        lock.release()


def _run_set(
    folder: Path,
    plan: dict[str, Any],
    summarise: Summarise,
    *,
    jobs: int,
    backend: str,
    quiet: bool,
    on_ended: Callable[[Task], None] | None = None,
    pool: ProcessPoolExecutor | None = None,
) -> None:
    tasks = tasks_of(folder, plan)
    by_seed = len(plan["cells"]) == 1  # reproduce: count the seeds instead of the one cell
    progress = SetProgress(
        len(tasks) if by_seed else len(plan["cells"]),
        sum(t.total_slots for t in tasks),
        quiet=quiet,
        unit="seeds" if by_seed else "cells",
    )
    seeds_left = {index: len(plan["seeds"]) for index in range(len(plan["cells"]))}
    try:
        for i, _summary in run_tasks(
            tasks, summarise, jobs=jobs, backend=backend, progress=progress, pool=pool
        ):
            progress.slots += tasks[i].total_slots
            seeds_left[tasks[i].cell] -= 1
            if by_seed:
                ended = len(plan["seeds"]) - seeds_left[0]
            else:
                ended = sum(1 for n in seeds_left.values() if n == 0)
            progress.update(cells=ended)
            if on_ended is not None:
                on_ended(tasks[i])
    finally:
        progress.close()
