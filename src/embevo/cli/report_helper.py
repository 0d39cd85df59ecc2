"""A one-process `embevo reproduce` draws its figures and writes its report in a second
process, on a core that would otherwise idle.

With `--jobs 1` (`--quick`'s default: its runs are too short to pay for a pool), the
seeds run one after the other in the command's process and the other core waits. The
helper starts with the command: it imports matplotlib and the report's modules while the
first seed runs, draws each seed's own figures and learning curves as the seed ends
(`SeedDrafts.seed_ended`, while the command runs the next seed), then writes the report
(`write_reproduce_report`). The command itself imports no matplotlib. The files are the
same as when one process does everything: the same functions on the same databases.
"""

from __future__ import annotations

import os
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path
from typing import Any

_drafts: Any = None  # in the helper: its SeedDrafts, kept from seed to seed


class ReportHelper:
    """The helper process of one reproduce: `seed_ended` as `SeedDrafts.seed_ended` (its
    work queued in order), `report` as `write_reproduce_report` (after every seed's)."""

    def __init__(self, folder: Path, plan: dict[str, Any]) -> None:
        import multiprocessing

        from embevo.experiment import lifecycle

        lifecycle.quiet_tracker()
        self._pool = ProcessPoolExecutor(
            max_workers=1,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=lifecycle.worker_init,  # dies with this process, leaves it Ctrl-C
            initargs=(os.getpid(),),
        )
        with lifecycle.spawning():
            self._pending: list[Future] = [self._pool.submit(_start, folder, plan)]

    def seed_ended(self, seed: int) -> None:
        self._pending.append(self._pool.submit(_seed_ended, seed))

    def report(self, *args: Any, **kwargs: Any) -> dict[str, Any]:
        """`write_reproduce_report(*args, drafts=<the helper's>, **kwargs)`, in the helper;
        an error of the helper's work is raised here."""
        for future in self._pending:
            future.result()
        self._pending = []
        return self._pool.submit(_report, *args, **kwargs).result()

    def close(self) -> None:
        """Stop the helper (its work unfinished is dropped: the command is ending)."""
        self._pool.shutdown(wait=False, cancel_futures=True)


def _start(folder: Path, plan: dict[str, Any]) -> None:
    global _drafts
    import embevo.analysis.claim_figures  # noqa: F401  (matplotlib, before the first seed ends)
    import embevo.analysis.plots  # noqa: F401
    from embevo.analysis.report import SeedDrafts

    _drafts = SeedDrafts(folder, plan)


def _seed_ended(seed: int) -> None:
    _drafts.seed_ended(seed)


def _report(*args: Any, **kwargs: Any) -> dict[str, Any]:
    from embevo.analysis.report import write_reproduce_report

    return write_reproduce_report(*args, drafts=_drafts, **kwargs)
