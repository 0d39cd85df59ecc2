"""Run an experiment: every run of every algorithm, in chunks of `checkpoint_every` slots.

The runs are split into *batches* (a swarm's robots always in one). A batch lives in memory
for the whole run: its algorithms and its `BatchWorld` (each robot in its own copy of the
arena, or all sharing one for a swarm) go on from chunk to chunk; they are rebuilt from the
database only when a run starts or resumes (`--resume`). Each chunk of each batch returns
what changed: the new slot rows, the hall-of-fame entries closed in the chunk (drained out
of the live algorithm, so that an unbounded hall of fame lives in the database, not in
memory) and the small live state, which the single writer (this process) saves in one
transaction. So a chunk's cost does not grow with the run's length.

Batches run in this process (`--jobs 1`), in long-lived worker processes that stream their
chunks back (`--jobs N`), or in Ray actors (`--backend ray`); as the runs are independent
and every random stream is spawned from the root seed, the results are the same in every
case.

The pieces: `chunks` (a run's chunk and its results), `stepping` (a slot in stoppable
pieces), `batches` (runs alive from chunk to chunk), `planning` (plans, resumes, groups),
`backends` (this process, worker processes, Ray) and `creation` (a new experiment, made
atomically). This module drives them: `execute` runs an experiment to its end.
"""

from __future__ import annotations

from collections.abc import Callable

from embevo.errors import EmbevoError
from embevo.experiment import lifecycle
from embevo.experiment.backends import stream as chunk_stream
from embevo.experiment.chunks import arena_and_robot, brain
from embevo.experiment.creation import new_experiment, refuse_foreign
from embevo.experiment.planning import groups as make_groups
from embevo.experiment.planning import pending_chunks, plan_runs, start_poses
from embevo.experiment.stepping import clear_stop, request_stop
from embevo.experiment.store import Store

__all__ = [
    "arena_and_robot",
    "brain",
    "clear_stop",
    "execute",
    "new_experiment",
    "plan_runs",
    "refuse_foreign",
    "request_stop",
    "start_poses",
]


def execute(
    store: Store,
    *,
    jobs: int = 1,
    backend: str = "local",
    progress: Callable[[int, int, int], None] | None = None,
) -> None:
    """Run every unfinished run of the experiment in `store` to its end.

    The folder is locked for the whole run (a second writer is refused); `store` keeps the
    lock if it already held it."""
    locked_here = not store.locked
    store.lock()
    try:
        config = store.config()
        planned = len(config.algorithms) * config["runs"] * config["robots"]
        n_runs = len(store.runs())
        if n_runs != planned:
            raise EmbevoError(
                f"{store.path}: holds {n_runs} runs but its config plans {planned} "
                "(a damaged database, or not made by `embevo run`)"
            )
        total_slots = n_runs * config["slots"]
        chunks = pending_chunks(store)
        store.save_progress([])  # an experiment whose runs all ended gets its hall of fame
        if not chunks:
            return
        stream = chunk_stream(config, make_groups(chunks, jobs), jobs, backend)
        try:
            for results in stream:
                lifecycle.check_parent()  # a worker of a sweep writes nothing once orphaned
                store.save_progress(results)
                if progress is not None:
                    done, finished = store.progress()
                    progress(done, total_slots, finished)
        except EmbevoError as error:
            if str(store.path) in str(error):
                raise
            raise EmbevoError(f"{store.path}: {error}") from None
        finally:
            stream.close()
    finally:
        if locked_here:
            store.release_lock()
