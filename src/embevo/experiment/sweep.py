"""Many experiments in one folder: cells (config changes) x root seeds, resumable.

`embevo reproduce --seeds N` is one cell (the paper's protocol) over N seeds; `embevo sweep`
is the full factorial of its `--grid` keys, each cell over N seeds. Every (cell, seed) is an
ordinary experiment in its own folder (`DIR/[cells/0003/]seed-2010/results.sqlite`, what
`embevo run` makes), run to its end, validated, and summarised to `summary.json` beside its
database. The plan (`DIR/plan.json`) is written only once every cell's config has been
checked, so a bad grid leaves nothing behind; `load_plan` reads it back to resume, and only
the experiments without a summary run again (each from its last checkpoint). As the
experiments are independent and each is deterministic, the results do not depend on
`--jobs`, the backend, or an interruption.
"""

from __future__ import annotations

import itertools
import json
import os
import shutil
import sqlite3
import sys
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from embevo.errors import EmbevoError
from embevo.experiment.config import ExperimentConfig, apply_overrides, parse_value, validate
from embevo.experiment.ray_backend import start_ray

PLAN = "plan.json"
SUMMARY = "summary.json"
DB_NAME = "results.sqlite"


# -- the plan ------------------------------------------------------------------------


def parse_grid(items: list[str]) -> dict[str, list[str]]:
    """`--grid KEY=V1,V2,...` items as {key: [value texts]}, in the order given."""
    grid: dict[str, list[str]] = {}
    for item in items:
        key, sep, values = item.partition("=")
        key = key.strip()
        texts = [v.strip() for v in values.split(",")]
        if not sep or not key or not all(texts):
            raise EmbevoError(
                f"--grid {item!r}: expected KEY=V1,V2,..., e.g. --grid sensor_noise=0,0.05,0.1"
            )
        if key in ("seed", "name"):
            raise EmbevoError(f"--grid {item!r}: '{key}' is set by the sweep (use --seeds N)")
        if key in grid:
            raise EmbevoError(f"--grid {item!r}: key '{key}' is given twice")
        if len(set(texts)) != len(texts):
            raise EmbevoError(f"--grid {item!r}: a value is given twice")
        grid[key] = texts
    if not grid:
        raise EmbevoError("give at least one --grid KEY=V1,V2,...")
    return grid


def seed_list(first: int, n: int) -> list[int]:
    """The root seeds of a set: `first` (the config's seed), then the next ones."""
    return [first + k for k in range(n)]


def with_seed(config: dict[str, Any], seed: int) -> ExperimentConfig:
    return validate({**config, "seed": seed}, where="plan")


def check_runs(config: ExperimentConfig, folder: Path) -> None:
    """Refuse what `embevo run` refuses before it writes: runs that do not fit in memory or
    on disk, and those it cannot place (arena, start pose)."""
    from embevo.experiment.preflight import check_resources
    from embevo.experiment.runner import plan_runs

    check_resources(config, folder)
    plan_runs(config)


def sweep_cells(
    raw: dict[str, Any],
    where: str,
    overrides: list[str],
    grid: dict[str, list[str]],
    folder: Path,
) -> list[dict[str, Any]]:
    """Every cell of the full factorial grid with its checked config; the first bad cell
    raises the error `embevo run CONFIG --set KEY=VALUE --out FOLDER` gives for it."""
    cells = []
    for index, combo in enumerate(itertools.product(*grid.values())):
        sets = [f"{key}={text}" for key, text in zip(grid, combo, strict=True)]
        config = validate(apply_overrides(raw, overrides + sets), where=where)
        check_runs(config, folder)
        cells.append(
            {
                "params": {k: parse_value(t) for k, t in zip(grid, combo, strict=True)},
                "folder": f"cells/{index:04d}",
                "config": config.to_dict(),
            }
        )
    return cells


def write_plan(folder: Path, plan: dict[str, Any]) -> None:
    """Create the set's folder with its plan; refuse a folder that already holds one."""
    if (folder / PLAN).exists() or (folder / DB_NAME).exists():
        raise EmbevoError(f"{folder}: already holds an experiment (use --resume {folder})")
    folder.mkdir(parents=True, exist_ok=True)
    write_json(folder / PLAN, plan)


def load_plan(folder: Path, kind: str | None = None) -> dict[str, Any]:
    path = Path(folder) / PLAN
    try:
        plan = json.loads(path.read_text())
    except FileNotFoundError:
        raise EmbevoError(
            f"{folder}: no {kind or 'sweep or reproduce'} here (expected {PLAN})"
        ) from None
    except json.JSONDecodeError as error:
        raise EmbevoError(f"{path}: not a readable plan ({error})") from None
    if kind is not None and plan.get("kind") != kind:
        raise EmbevoError(f"{folder}: holds a {plan.get('kind')}, not a {kind}")
    return plan


def write_json(path: Path, data: Any) -> None:
    """Write JSON atomically: a killed process leaves the old file or the new, never half."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    os.replace(tmp, path)


# -- the tasks -----------------------------------------------------------------------


@dataclass(frozen=True)
class Task:
    """One experiment of the set: a cell's config at one root seed."""

    cell: int
    seed: int
    folder: str
    config: dict[str, Any]

    @property
    def total_slots(self) -> int:
        c = self.config
        return len(c["algorithms"]) * c["runs"] * c["robots"] * c["slots"]


def tasks_of(folder: Path, plan: dict[str, Any]) -> list[Task]:
    """Every (cell, seed) experiment of a plan, cell by cell, seeds in order."""
    return [
        Task(
            cell=index,
            seed=seed,
            folder=str(folder / cell["folder"] / f"seed-{seed}"),
            config=with_seed(cell["config"], seed).to_dict(),
        )
        for index, cell in enumerate(plan["cells"])
        for seed in plan["seeds"]
    ]


def summarise(store: Any) -> dict[str, Any]:
    """What the claims and the tables need of one finished, validated experiment: its
    report, each run's hall-of-fame size, the paper's selection of validation values, and
    each run's hall of fame with its current validation (`runs`: the claims resample runs)."""
    from embevo.analysis.report import build_report
    from embevo.analysis.selection import run_data
    from embevo.experiment.validate import current_validation

    config = store.config()
    meta = store.get_meta("validation") or {}
    sizes: dict[str, dict[int, int]] = {}
    for run in store.runs():
        sizes.setdefault(run["algorithm"], {})[run["run_id"]] = 0
    for label in config.algorithms:
        for entry in store.hall_of_fame(label):
            sizes[label][entry["run_id"]] += 1
    return {
        "seed": config["seed"],
        "report": build_report(store),
        "hall_of_fame_per_run": {
            label: list(sizes.get(label, {}).values()) for label in config.algorithms
        },
        "validation": {label: current_validation(store, label) for label in config.algorithms},
        "validation_top": meta.get("top", config["validation"]["top"]),
        "validation_meta": meta,
        "runs": {label: run_data(store, label) for label in config.algorithms},
    }


def _open(folder: Path, config: ExperimentConfig) -> Any:
    """The experiment's store, created whole or not at all: made under another name, then
    renamed, so that a kill while registering the runs leaves nothing to resume from."""
    from embevo.experiment.runner import new_experiment
    from embevo.experiment.store import Store

    if not (folder / DB_NAME).exists():
        making = folder.with_name(folder.name + ".creating")
        shutil.rmtree(making, ignore_errors=True)
        new_experiment(making, config).close()
        folder.parent.mkdir(parents=True, exist_ok=True)
        os.replace(making, folder)
    return Store(folder)


def run_task(
    task: Task,
    *,
    jobs: int = 1,
    backend: str = "local",
    progress: Callable[[int, int, int], None] | None = None,
) -> dict[str, Any]:
    """Run, validate and summarise one experiment (or read its summary if it has one)."""
    from embevo.experiment.runner import execute
    from embevo.experiment.validate import validate_experiment

    folder = Path(task.folder)
    if (folder / SUMMARY).exists():
        return json.loads((folder / SUMMARY).read_text())
    start = time.perf_counter()
    with _open(folder, validate(task.config, where=str(folder))) as store:
        execute(store, jobs=jobs, backend=backend, progress=progress)
        validate_experiment(store, rules=True)
        summary = summarise(store)
    summary["wall_seconds"] = time.perf_counter() - start
    summary["disk_bytes"] = (folder / DB_NAME).stat().st_size
    write_json(folder / SUMMARY, summary)
    return summary


def finished_summaries(
    folder: Path, plan: dict[str, Any]
) -> Iterator[tuple[int, list[dict[str, Any]]]]:
    """(cell index, summaries of its finished seeds in seed order), cell by cell, for the
    cells with at least one finished seed; read lazily, so memory stays one cell's worth."""
    tasks = tasks_of(Path(folder), plan)
    for index in range(len(plan["cells"])):
        summaries = []
        for task in tasks[index * len(plan["seeds"]) : (index + 1) * len(plan["seeds"])]:
            summary = current_summary(Path(task.folder))
            if summary is not None:
                summaries.append(summary)
        if summaries:
            yield index, summaries


def current_summary(folder: Path) -> dict[str, Any] | None:
    """A finished experiment's summary (None if it has none), made again from its database
    when that was validated since (`embevo validate` on the seed's folder) or when it
    predates the per-run data; a validation that does not cover what the selection rules
    need is redone first (keeping its `top`)."""
    from embevo.experiment.store import Store
    from embevo.experiment.validate import validate_experiment

    path = folder / SUMMARY
    if not path.exists():
        return None
    summary = json.loads(path.read_text())
    if not (folder / DB_NAME).exists():
        return summary
    with Store(folder) as store:
        meta = store.get_meta("validation")
        if "runs" in summary and summary.get("validation_meta") == meta:
            return summary
        if not isinstance(meta, dict) or meta.get("covers") != "rules":
            top = meta.get("top") if isinstance(meta, dict) else None
            validate_experiment(store, top=top, rules=True)
        fresh = summarise(store)
    fresh["wall_seconds"] = summary.get("wall_seconds")
    fresh["disk_bytes"] = summary.get("disk_bytes")
    write_json(path, fresh)
    return fresh


def slots_done(task: Task) -> int:
    """The slots an experiment has run so far, read from its database (0 if not begun)."""
    path = Path(task.folder) / DB_NAME
    if (Path(task.folder) / SUMMARY).exists():
        return task.total_slots
    if not path.exists():
        return 0
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=1.0)
        try:
            return int(db.execute("SELECT COALESCE(SUM(slots_done), 0) FROM runs").fetchone()[0])
        finally:
            db.close()
    except sqlite3.Error:
        return 0


def run_tasks(
    tasks: list[Task],
    *,
    jobs: int,
    backend: str,
    progress: SetProgress | None = None,
) -> Iterator[tuple[int, dict[str, Any]]]:
    """(index, summary) of every task as it ends. With at least `jobs` tasks to run, each
    runs whole in a worker (processes, or Ray tasks); with fewer, one after the other, each
    spreading its runs over `jobs` (so `--seeds 1 --jobs 2` uses both cores)."""
    finished = [(Path(t.folder) / SUMMARY).exists() for t in tasks]
    done = [i for i, ended in enumerate(finished) if ended]
    todo = [i for i, ended in enumerate(finished) if not ended]
    for i in done:
        yield i, run_task(tasks[i])
    if not todo:
        return
    if len(todo) < jobs or jobs == 1:
        for i in todo:
            base = progress.slots if progress else 0

            def tick(slots: int, _total: int, _runs: int, base: int = base) -> None:
                if progress:
                    progress.update(slots=base + slots)

            yield i, run_task(tasks[i], jobs=jobs, backend=backend, progress=tick)
        return
    if backend == "ray":
        yield from _ray_tasks(tasks, todo, jobs, progress)
    else:
        yield from _pool_tasks(tasks, todo, jobs, progress)


def _watch(tasks: list[Task], running: set[int], progress: SetProgress | None) -> None:
    if progress is not None and progress.enabled:
        progress.update(live=sum(slots_done(tasks[i]) for i in running))


def _pool_tasks(
    tasks: list[Task], todo: list[int], jobs: int, progress: SetProgress | None
) -> Iterator[tuple[int, dict[str, Any]]]:
    import multiprocessing

    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"))
    try:
        futures = {pool.submit(run_task, tasks[i]): i for i in todo}
        waiting = set(futures)
        while waiting:
            finished, waiting = wait(waiting, timeout=0.5, return_when=FIRST_COMPLETED)
            for future in sorted(finished, key=futures.__getitem__):
                yield futures[future], future.result()
            _watch(tasks, {futures[f] for f in waiting if f.running()}, progress)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _ray_tasks(
    tasks: list[Task], todo: list[int], jobs: int, progress: SetProgress | None
) -> Iterator[tuple[int, dict[str, Any]]]:
    start_ray(jobs)
    import ray

    remote = ray.remote(run_task)
    refs = {remote.remote(tasks[i]): i for i in todo}
    waiting = list(refs)
    while waiting:
        finished, waiting = ray.wait(waiting, num_returns=1, timeout=0.5)
        for ref in finished:
            yield refs[ref], ray.get(ref)
        started = {refs[r] for r in waiting if Path(tasks[refs[r]].folder).exists()}
        _watch(tasks, started, progress)


# -- progress on a terminal ----------------------------------------------------------


class SetProgress:
    """Two rich progress bars, cells (or seeds) and slots, when stderr is a terminal."""

    def __init__(
        self, n_cells: int, total_slots: int, *, quiet: bool = False, unit: str = "cells"
    ) -> None:
        self.enabled = not quiet and sys.stderr.isatty()
        self.slots = 0  # slots of the experiments that have ended
        self.start = time.perf_counter()
        self._bar = None
        if self.enabled:
            from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn
            from rich.progress import Progress as RichProgress

            self._bar = RichProgress(
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[rate]}"),
                TimeRemainingColumn(),
            )
            self._cells = self._bar.add_task(unit, total=n_cells, rate="")
            self._slots = self._bar.add_task("slots", total=total_slots, rate="")
            self._bar.start()

    def update(self, *, slots: int | None = None, live: int = 0, cells: int | None = None) -> None:
        """`slots`: slots of ended experiments (or of ended + the one running in process);
        `live`: slots so far of those running elsewhere; `cells`: cells ended."""
        if self._bar is None:
            return
        shown = (self.slots if slots is None else slots) + live
        rate = shown / max(time.perf_counter() - self.start, 1e-9)
        self._bar.update(self._slots, completed=shown, rate=f"{rate:,.0f} slots/s")
        if cells is not None:
            self._bar.update(self._cells, completed=cells)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()


def run_set(
    folder: Path,
    plan: dict[str, Any],
    *,
    jobs: int,
    backend: str,
    quiet: bool,
) -> None:
    """Run every experiment of the plan in `folder` to its summary, showing the progress
    of cells (a cell ends with its last seed) and of slots."""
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
        for i, _summary in run_tasks(tasks, jobs=jobs, backend=backend, progress=progress):
            progress.slots += tasks[i].total_slots
            seeds_left[tasks[i].cell] -= 1
            if by_seed:
                ended = len(plan["seeds"]) - seeds_left[0]
            else:
                ended = sum(1 for n in seeds_left.values() if n == 0)
            progress.update(cells=ended)
    finally:
        progress.close()
