"""The progress of a long run, or of a set of experiments, on a terminal."""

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
