"""Helpers shared by the experiment tests."""

from __future__ import annotations

import contextlib

from embevo.experiment.runner import execute
from embevo.experiment.store import Store


def execute_until(store: Store, *, jobs: int = 1, stop_after: int | None = None) -> None:
    """`execute` the experiment, interrupted as by Ctrl-C at its `stop_after`-th progress
    report (None: to its end)."""
    calls = []

    def progress(*_):
        calls.append(1)
        if stop_after is not None and len(calls) >= stop_after:
            raise KeyboardInterrupt

    with contextlib.suppress(KeyboardInterrupt):
        execute(store, jobs=jobs, progress=progress)
