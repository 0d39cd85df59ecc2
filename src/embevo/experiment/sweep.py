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
import math
import os
import shutil
import sqlite3
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from embevo.errors import EmbevoError
from embevo.experiment import lifecycle
from embevo.experiment.config import ExperimentConfig, apply_overrides, parse_value, validate
from embevo.experiment.limits import MAX_CELLS, MAX_EXPERIMENTS, MAX_SEEDS
from embevo.experiment.ray_backend import start_ray

# What a finished, validated experiment's summary is made with (`summary.json`): given by the
# caller (`embevo.analysis.summary.summarise`), so that this module needs no analysis.
Summarise = Callable[[Any], dict[str, Any]]


class SetProgress(Protocol):
    """What `run_tasks` tells of a set's progress (`embevo.cli.progress.SetProgress`)."""

    enabled: bool
    slots: int  # slots of the experiments that have ended

    def update(self, *, slots: int | None = None, live: int = 0) -> None: ...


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
    cells = math.prod(len(texts) for texts in grid.values())
    if cells > MAX_CELLS:
        sizes = " x ".join(str(len(texts)) for texts in grid.values())
        raise EmbevoError(
            f"--grid: {sizes} values make {cells:,} cells, more than the limit {MAX_CELLS:,}"
        )
    return grid


def seed_count(text: str) -> int:
    """`--seeds`: an integer from 1 to MAX_SEEDS, else a clear error; the one bound check of
    every command that takes it (reproduce's `auto` is taken before it)."""
    shown = text if len(text) <= 40 else text[:30] + "..."
    try:
        n = int(text)
    except ValueError:
        raise EmbevoError(f"--seeds: expected an integer, got {shown!r}") from None
    if not 1 <= n <= MAX_SEEDS:
        raise EmbevoError(f"--seeds: expected an integer from 1 to {MAX_SEEDS:,}, got {shown}")
    return n


def seed_list(first: int, n: int) -> list[int]:
    """The root seeds of a set: `first` (the config's seed), then the next ones."""
    from embevo.experiment.config import MAX_SEED

    if first + n - 1 > MAX_SEED:
        raise EmbevoError(
            f"--seeds {n}: the seeds from {first} would pass the largest seed, 2**63 - 1"
        )
    return [first + k for k in range(n)]


# Keys that change neither where the first run starts nor how its algorithms are built:
# cells that differ only in them are placed once (`check_runs`).
PLACEMENT_FREE = (
    "name",
    "runs",
    "sensor_noise",
    "motor_noise",
    "radio_range",
    "recovery_steps",
    "evaluation_steps",
    "checkpoint_every",
    "fitness",
    "validation",
)


def check_runs(config: ExperimentConfig, folder: Path, placed: set[str] | None = None) -> None:
    """Refuse what `embevo run` refuses before it writes: runs that do not fit in memory or
    on disk, and those it cannot place (arena, start pose), checked on the first run of
    each algorithm (each experiment places all of its runs again when it starts). `placed`
    remembers the cells already placed, so that a grid of noise levels is placed once."""
    from embevo.experiment.planning import plan_runs
    from embevo.experiment.preflight import check_resources

    check_resources(config, folder)
    key = json.dumps({k: v for k, v in config.data.items() if k not in PLACEMENT_FREE})
    if placed is None or key not in placed:
        plan_runs(config, first_only=True)
        if placed is not None:
            placed.add(key)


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
    placed: set[str] = set()
    for index, combo in enumerate(itertools.product(*grid.values())):
        sets = [f"{key}={text}" for key, text in zip(grid, combo, strict=True)]
        config = validate(apply_overrides(raw, overrides + sets), where=where)
        check_runs(config, folder, placed)
        cells.append(
            {
                "params": {k: parse_value(t) for k, t in zip(grid, combo, strict=True)},
                "folder": f"cells/{index:04d}",
                "config": config.to_dict(),
            }
        )
    return cells


def check_experiments(n_cells: int, n_seeds: int) -> int:
    """Refuse more than MAX_EXPERIMENTS experiments (cells x seeds); return how many."""
    experiments = n_cells * n_seeds
    if experiments > MAX_EXPERIMENTS:
        raise EmbevoError(
            f"--seeds {n_seeds:,} x {n_cells:,} cells make {experiments:,} experiments, more"
            f" than the limit {MAX_EXPERIMENTS:,}"
        )
    return experiments


def check_plan(folder: Path, plan: dict[str, Any]) -> float:
    """Refuse a plan whose experiments (cells x seeds) are too many or whose slot rows
    would not fit on the disk of `folder`, all together; return its compute estimate in
    seconds on one core (`preflight.compute_seconds`)."""
    from embevo.experiment.preflight import _size, compute_seconds, disk_bytes, free_disk

    n_seeds = len(plan["seeds"])
    experiments = check_experiments(len(plan["cells"]), n_seeds)
    configs = [ExperimentConfig(cell["config"]) for cell in plan["cells"]]
    disk = n_seeds * sum(disk_bytes(c) for c in configs)
    free = free_disk(folder)
    if disk > free:
        raise EmbevoError(
            f"{experiments:,} experiments need at least {_size(disk)} of disk for their slot"
            f" rows, more than the {_size(free)} free at {folder}"
        )
    return n_seeds * sum(compute_seconds(c) for c in configs)


def write_plan(folder: Path, plan: dict[str, Any]) -> None:
    """Create the set's folder with its plan; refuse a folder that already holds one."""
    from embevo.experiment.creation import refuse_foreign

    if (folder / PLAN).exists() or (folder / DB_NAME).exists():
        raise EmbevoError(f"{folder}: already holds an experiment (use --resume {folder})")
    refuse_foreign(folder)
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
    except (ValueError, RecursionError) as error:  # not JSON, not UTF-8, nested too deep
        raise EmbevoError(f"{path}: not a readable plan ({type(error).__name__})") from None
    except OSError as error:
        raise EmbevoError(f"{path}: cannot read the plan ({error.strerror})") from None
    if not isinstance(plan, dict):
        raise EmbevoError(f"{path}: not a readable plan (expected a table)")
    if kind is not None and plan.get("kind") != kind:
        raise EmbevoError(f"{folder}: holds a {plan.get('kind')}, not a {kind}")
    seeds, cells = plan.get("seeds"), plan.get("cells")
    if not (isinstance(seeds, list) and seeds and all(type(x) is int for x in seeds)):
        raise EmbevoError(f"{path}: its 'seeds' must be a list of integers")
    if not (isinstance(cells, list) and cells and all(isinstance(c, dict) for c in cells)):
        raise EmbevoError(f"{path}: its 'cells' must be a list of tables")
    for index, cell in enumerate(cells):  # once per cell: its seeds differ in the seed alone
        if cell.get("folder") not in ("", f"cells/{index:04d}"):  # never a path elsewhere
            raise EmbevoError(f"{path}: cell {index}'s folder must be 'cells/{index:04d}'")
        validate(cell.get("config"), where=f"{path}: cell {index}", load_code=False)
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
            config={**cell["config"], "seed": seed},  # checked by run_task before it runs
        )
        for index, cell in enumerate(plan["cells"])
        for seed in plan["seeds"]
    ]


def _open(folder: Path, config: ExperimentConfig) -> Any:
    """The experiment's store, created whole or not at all: made under another name, then
    renamed, so that a kill while registering the runs leaves nothing to resume from."""
    from embevo.experiment.creation import new_experiment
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
    summarise: Summarise,
    *,
    jobs: int = 1,
    backend: str = "local",
    progress: Callable[[int, int, int], None] | None = None,
) -> dict[str, Any]:
    """Run, validate and summarise one experiment (or read its summary if it has one)."""
    folder = Path(task.folder)
    if (folder / SUMMARY).exists():
        return json.loads((folder / SUMMARY).read_text())
    seconds = run_unsummarised(task, jobs=jobs, backend=backend, progress=progress)
    return write_summary(task, summarise, seconds)


def run_unsummarised(
    task: Task,
    *,
    jobs: int = 1,
    backend: str = "local",
    progress: Callable[[int, int, int], None] | None = None,
) -> float:
    """Run and validate one experiment; its wall seconds. A worker process does this much
    and the parent summarises (`write_summary`): the summary's tables need SciPy, which a
    worker then never imports (its second of CPU, once per worker)."""
    from embevo.experiment.runner import execute
    from embevo.experiment.validate import validate_experiment

    folder = Path(task.folder)
    start = time.perf_counter()
    with _open(folder, validate(task.config, where=str(folder))) as store:
        execute(store, jobs=jobs, backend=backend, progress=progress)
        lifecycle.check_parent()
        validate_experiment(store, rules=True)
    return time.perf_counter() - start


def write_summary(task: Task, summarise: Summarise, seconds: float = 0.0) -> dict[str, Any]:
    """Summarise a run, validated experiment into its `summary.json` (what marks it
    finished); `seconds`: what running it took, to which the summary's own time is added."""
    from embevo.experiment.store import Store

    folder = Path(task.folder)
    start = time.perf_counter()
    with Store(folder) as store:
        summary = summarise(store)
    summary["wall_seconds"] = seconds + time.perf_counter() - start
    summary["disk_bytes"] = (folder / DB_NAME).stat().st_size
    lifecycle.check_parent()  # an orphaned worker writes nothing
    write_json(folder / SUMMARY, summary)
    return summary


def finished_summaries(
    folder: Path, plan: dict[str, Any], summarise: Summarise
) -> Iterator[tuple[int, list[dict[str, Any]]]]:
    """(cell index, summaries of its finished seeds in seed order), cell by cell, for the
    cells with at least one finished seed; read lazily, so memory stays one cell's worth."""
    tasks = tasks_of(Path(folder), plan)
    for index in range(len(plan["cells"])):
        summaries = []
        for task in tasks[index * len(plan["seeds"]) : (index + 1) * len(plan["seeds"])]:
            summary = current_summary(Path(task.folder), summarise)
            if summary is not None:
                summaries.append(summary)
        if summaries:
            yield index, summaries


def current_summary(folder: Path, summarise: Summarise) -> dict[str, Any] | None:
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


def start_pool(jobs: int) -> ProcessPoolExecutor:
    """`jobs` worker processes started now, each importing what a task runs with while this
    process goes on (its plan, the report's imports): what `run_tasks(pool=...)` runs the
    tasks on. Its interpreter's start and imports take a worker about a second."""
    import multiprocessing

    lifecycle.quiet_tracker()
    pool = ProcessPoolExecutor(
        max_workers=jobs,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=lifecycle.worker_init,  # the workers die with this process
        initargs=(os.getpid(),),
    )
    with lifecycle.spawning():  # the pool starts a worker per call submitted while none idles
        for _ in range(jobs):
            pool.submit(_worker_ready)
    return pool


def _worker_ready() -> None:
    """A worker's first call: the modules its tasks run with, imported before they come."""
    import embevo.experiment.runner  # noqa: F401
    import embevo.experiment.validate  # noqa: F401


def runs_in_pool(unfinished: int, jobs: int, backend: str) -> bool:
    """Whether `run_tasks` runs `unfinished` tasks in a local pool of `jobs` workers (at
    least `jobs` tasks, more than one job, not Ray): when `start_pool` is worth calling."""
    return jobs > 1 and unfinished >= jobs and backend != "ray"


def has_summary(task: Task) -> bool:
    """Whether the experiment has finished: its summary is written."""
    return (Path(task.folder) / SUMMARY).exists()


def run_tasks(
    tasks: list[Task],
    summarise: Summarise,
    *,
    jobs: int,
    backend: str,
    progress: SetProgress | None = None,
    pool: ProcessPoolExecutor | None = None,
) -> Iterator[tuple[int, dict[str, Any]]]:
    """(index, summary) of every task as it ends. With at least `jobs` tasks to run, each
    runs whole in a worker (processes, or Ray tasks); with fewer, one after the other, each
    spreading its runs over `jobs` (so `--seeds 1 --jobs 2` uses both cores). `pool`: the
    workers `start_pool(jobs)` started for the local backend, used for the tasks (and shut
    down however they end, or at once if the tasks need none)."""
    finished = [has_summary(t) for t in tasks]
    done = [i for i, ended in enumerate(finished) if ended]
    todo = [i for i, ended in enumerate(finished) if not ended]
    if pool is not None and not (todo and runs_in_pool(len(todo), jobs, backend)):
        pool.shutdown(wait=False, cancel_futures=True)
        pool = None
    for i in done:
        yield i, run_task(tasks[i], summarise)
    if not todo:
        return
    if len(todo) < jobs or jobs == 1:
        for i in todo:
            base = progress.slots if progress else 0

            def tick(slots: int, _total: int, _runs: int, base: int = base) -> None:
                if progress:
                    progress.update(slots=base + slots)

            yield i, run_task(tasks[i], summarise, jobs=jobs, backend=backend, progress=tick)
        return
    if backend == "ray":
        yield from _ray_tasks(tasks, summarise, todo, jobs, progress)
    else:
        yield from _pool_tasks(tasks, summarise, todo, pool or start_pool(jobs), progress)


def _watch(tasks: list[Task], running: set[int], progress: SetProgress | None) -> None:
    if progress is not None and progress.enabled:
        progress.update(live=sum(slots_done(tasks[i]) for i in running))


def _pool_tasks(
    tasks: list[Task],
    summarise: Summarise,
    todo: list[int],
    pool: ProcessPoolExecutor,
    progress: SetProgress | None,
) -> Iterator[tuple[int, dict[str, Any]]]:
    ended = False
    try:
        with lifecycle.spawning():  # a worker that died is started again on a submit
            futures = {pool.submit(run_unsummarised, tasks[i]): i for i in todo}
        waiting = set(futures)
        while waiting:
            finished, waiting = wait(waiting, timeout=0.5, return_when=FIRST_COMPLETED)
            for future in sorted(finished, key=futures.__getitem__):
                i = futures[future]
                yield i, write_summary(tasks[i], summarise, future.result())
            _watch(tasks, {futures[f] for f in waiting if f.running()}, progress)
        ended = True
    finally:
        if not ended:  # stopped (Ctrl-C, SIGTERM, an error): the running tasks are stopped
            for process in list((pool._processes or {}).values()):
                process.terminate()  # their last checkpoint is what a resume goes on from
        # Every task ended: the idle workers exit (most of a second of interpreter teardown)
        # while this process goes on to the report; the executor joins them before this
        # process exits.
        pool.shutdown(wait=not ended, cancel_futures=True)


def _ray_tasks(
    tasks: list[Task],
    summarise: Summarise,
    todo: list[int],
    jobs: int,
    progress: SetProgress | None,
) -> Iterator[tuple[int, dict[str, Any]]]:
    start_ray(jobs)
    import ray

    remote = ray.remote(run_unsummarised)
    refs = {remote.remote(tasks[i]): i for i in todo}
    waiting = list(refs)
    while waiting:
        finished, waiting = ray.wait(waiting, num_returns=1, timeout=0.5)
        for ref in finished:
            yield refs[ref], write_summary(tasks[refs[ref]], summarise, ray.get(ref))
        started = {refs[r] for r in waiting if Path(tasks[refs[r]].folder).exists()}
        _watch(tasks, started, progress)
