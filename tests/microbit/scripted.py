"""A HIL run on a scripted world, checked against embevo.core: shared by the micro:bit's
long-run test (tests/microbit/test_long_run.py) and benchmark (benchmarks/microbit_long.py).

The world's readings are 1 and its robot never turns; its speed at step k is `speed(k)`
(on the board's fixed-point grid), so that a slot's fitness, the sum of its scored speeds,
is exact on the board and in the host. The host (`HilHost`, with its resume after a board
reset) runs the board; `embevo.core`'s algorithm is told the same fitnesses, and the two
must take the same decision at every slot and keep the same genomes (within the board's
single precision)."""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from typing import Any
from unittest import mock

import numpy as np

from embevo.core import OnePlusOneOnline, RestartOnline
from embevo.hil.host import HilHost, HilResult, HilSettings, Transport


def speed(k: int) -> float:
    """The robot's speed after step k."""
    return ((k * 7919) % 97 + 1) / 128.0


class ScriptedWorld:
    """As much of `BatchWorld` as `HilHost` uses, for one robot."""

    def __init__(self) -> None:
        self.k = 0
        self.readings = np.ones((1, 8))

    def reset(self, starts: Any) -> None:
        self.k = 0

    def get_state(self) -> dict[str, np.ndarray]:
        return {"k": np.array(self.k), "speeds": np.array([[speed(self.k), 0.0]])}

    def set_state(self, state: dict[str, Any]) -> None:
        self.k = int(state["k"])

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, None]:
        self.k += 1
        return self.readings, np.array([[speed(self.k), 0.0]]), None


@contextlib.contextmanager
def scripted_world() -> Iterator[None]:
    """`HilHost` runs on a `ScriptedWorld` meanwhile."""
    with mock.patch("embevo.hil.host.make_world", lambda settings: (ScriptedWorld(), None)):
        yield


class ResetAt(Transport):
    """A transport that calls `reset()` instead of writing the STEP line of step `step`
    (the reset board loses it)."""

    def __init__(self, inner: Transport, reset: Any, step: int) -> None:
        self.inner, self.reset, self.step = inner, reset, step
        self.description = inner.description

    def write(self, data: bytes) -> None:
        if self.step is not None and data.startswith(f"STEP {self.step} ".encode()):
            self.step = None
            self.reset()
            return
        self.inner.write(data)

    def readline(self, timeout: float) -> bytes:
        return self.inner.readline(timeout)

    def close(self) -> None:
        self.inner.close()


def run_against_core(transport: Transport, settings: HilSettings) -> tuple[HilResult, Any]:
    """The scripted run over `transport`, and the core's algorithm told the same
    fitnesses; raises AssertionError at the first slot where they differ."""
    params = settings.algorithm_params()
    core = (RestartOnline if settings.algorithm == "restart" else OnePlusOneOnline)(**params)
    with scripted_world():
        result = HilHost(transport, settings, timeout=20.0, hello_timeout=60.0).run()
    for report in result.slots:
        core.ask()
        kind = core.candidate_kind
        where = f"slot {report.slot}"
        fitness = round(report.fitness * 128) / 128  # (the script's exact fitness)
        assert abs(fitness - report.fitness) < 1e-6, where
        event = core.tell(fitness)
        assert (report.kind, report.event) == (kind, event), where
        assert math.isclose(report.sigma, core.sigma, rel_tol=1e-5), where
        assert report.reevaluations == core.reevaluations, where
    core.finish()
    assert len(result.hall_of_fame) == len(core.hall_of_fame)
    for got, want in zip(result.hall_of_fame, core.hall_of_fame, strict=True):
        assert math.isclose(got["score"], want.score, rel_tol=1e-6)
        assert got["adopted_at"] == want.adopted_at
        assert (got["evaluations"], got["ended_by"]) == (want.evaluations, want.ended_by)
        assert np.allclose(got["genome"], want.genome, atol=1e-3)  # (single precision)
    assert np.allclose(result.champion, core.champion, atol=1e-3)
    return result, core
