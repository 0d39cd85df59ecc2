"""The progress of a long run on a terminal."""

from __future__ import annotations

import sys
import time


class Progress:
    """A rich progress bar (runs done, slots per second, time left) when stderr is a terminal."""

    def __init__(self, title: str, n_runs: int, *, quiet: bool = False) -> None:
        self.enabled = not quiet and sys.stderr.isatty()
        self.n_runs = n_runs
        self.start = time.perf_counter()
        self._bar = None
        if self.enabled:
            from rich.progress import (
                BarColumn,
                TextColumn,
                TimeRemainingColumn,
            )
            from rich.progress import Progress as RichProgress

            self._bar = RichProgress(
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                TextColumn("{task.fields[runs]}"),
                TextColumn("{task.fields[rate]}"),
                TimeRemainingColumn(),
                transient=False,
            )
            self._task = self._bar.add_task(title, total=1, runs="", rate="")
            self._bar.start()

    def __call__(self, slots_done: int, total_slots: int, runs_done: int) -> None:
        if self._bar is None:
            return
        rate = slots_done / max(time.perf_counter() - self.start, 1e-9)
        self._bar.update(
            self._task,
            total=total_slots,
            completed=slots_done,
            runs=f"runs {runs_done}/{self.n_runs}",
            rate=f"{rate:,.0f} slots/s",
        )

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()
