"""Where a run's batches are stepped: in this process (`--jobs 1`), in long-lived worker
processes that stream their chunks back (`--jobs N`), or in Ray actors (`--backend ray`).
As the runs are independent and every random stream is spawned from the root seed, the
results are the same in every case."""

from __future__ import annotations

import os
import pickle
from collections.abc import Iterator
from typing import Any

from embevo.errors import EmbevoError
from embevo.experiment import lifecycle
from embevo.experiment.batches import Worker
from embevo.experiment.chunks import ChunkResult, RunChunk
from embevo.experiment.config import ExperimentConfig
from embevo.experiment.planning import shares
from embevo.experiment.ray_backend import start_ray


def stream(
    config: ExperimentConfig, groups: list[list[RunChunk]], jobs: int, backend: str
) -> Iterator[list[ChunkResult]]:
    """The chunk results of these groups of runs, each list saved in one transaction."""
    if backend == "ray":
        start_ray(jobs)
        return _stream_ray(config, groups, jobs)
    if jobs > 1:
        return _stream_processes(config, groups, jobs)
    return _stream_here(config, groups)


def _stream_here(
    config: ExperimentConfig, groups: list[list[RunChunk]]
) -> Iterator[list[ChunkResult]]:
    worker = Worker(config, groups)
    while (out := worker.step()) is not None:
        yield from out


def _worker_main(config: ExperimentConfig, groups: list[list[RunChunk]], queue: Any) -> None:
    """A worker process (started by `lifecycle.run_as_worker`, so dying with its parent):
    its batches, stepped chunk by chunk, each chunk sent to the writer."""
    try:
        worker = Worker(config, groups)
        while (out := worker.step()) is not None:
            for results in out:
                queue.put(("results", results))
        queue.put(("done", None))
    except EmbevoError as error:
        queue.put(("error", str(error)))
    except BaseException:  # noqa: BLE001 - reported to the parent, which raises it
        import traceback

        queue.put(("crash", traceback.format_exc()))


def _stream_processes(
    config: ExperimentConfig, groups: list[list[RunChunk]], jobs: int
) -> Iterator[list[ChunkResult]]:
    """Long-lived worker processes (spawned, dying with this one), streaming their chunks."""
    import multiprocessing
    import queue as queues

    context = multiprocessing.get_context("spawn")
    lifecycle.quiet_tracker()
    dealt = shares(groups, jobs)
    channel = context.Queue(maxsize=8 * len(dealt))  # back-pressure: the writer sets the pace
    workers = [
        context.Process(
            target=lifecycle.run_as_worker,  # dies with us before its heavy imports
            args=(os.getpid(), pickle.dumps((_worker_main, (config, share))), channel),
            daemon=True,
        )
        for share in dealt
    ]
    try:
        with lifecycle.spawning():
            for w in workers:
                w.start()
        running = len(workers)
        while running:
            try:
                kind, payload = channel.get(timeout=1.0)
            except queues.Empty:
                dead = [w for w in workers if w.exitcode not in (None, 0)]
                if dead:
                    raise EmbevoError(
                        f"a worker process died (exit code {dead[0].exitcode}); "
                        "the results so far are saved: go on with `embevo run --resume`"
                    ) from None
                continue
            if kind == "results":
                yield payload
            elif kind == "done":
                running -= 1
            elif kind == "error":
                raise EmbevoError(payload)
            else:
                raise RuntimeError(f"a worker process failed:\n{payload}")
    finally:
        started = [w for w in workers if w.pid is not None]  # a stop may come while spawning
        for w in started:
            if w.is_alive():
                w.terminate()
        for w in started:
            w.join(timeout=5)
            if w.is_alive():
                w.kill()
                w.join()
        channel.close()
        channel.cancel_join_thread()


def _stream_ray(
    config: ExperimentConfig, groups: list[list[RunChunk]], jobs: int
) -> Iterator[list[ChunkResult]]:
    """One Ray actor per share of the batches, each asked for its next chunk in turn."""
    import ray

    actor_class = ray.remote(num_cpus=1)(Worker)
    actors = [actor_class.remote(config, share) for share in shares(groups, jobs)]
    try:
        pending = {a.step.remote(): a for a in actors}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            actor = pending.pop(ready[0])
            out = ray.get(ready[0])
            if out is None:
                continue
            yield from out
            pending[actor.step.remote()] = actor
    finally:
        for a in actors:
            ray.kill(a)
