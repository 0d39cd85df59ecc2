"""One slot of a batch world in compiled pieces, so that a stop (Ctrl-C, SIGTERM) asked for
in this process is honoured within a piece, not at the end of a long slot."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np

# Robot-steps per compiled call: a long slot runs in pieces of about this many (about 0.02 s
# of CPU each with the paper's robot; the call itself costs some 50 us), and Python, which
# looks at Ctrl-C and SIGTERM only between them, stops a run within one piece.
PIECE_STEPS = 50_000


_stop = threading.Event()  # set by a Ctrl-C or SIGTERM handler (`embevo run`)


def request_stop() -> None:
    """Ask the run in this process to stop at its next slot or piece of a slot."""
    _stop.set()


def clear_stop() -> None:
    _stop.clear()


def _check_stop() -> None:
    if _stop.is_set():
        raise KeyboardInterrupt


def run_slot(world: Any, genomes: np.ndarray, recovery_steps: int, evaluation_steps: int) -> Any:
    """One slot of `world`, in pieces of about `PIECE_STEPS` robot-steps when longer: each
    piece goes on from the last one's fitness, bit-identical to one `world.run_slot`.
    A stop asked for (`request_stop`) is honoured before each piece."""
    steps = recovery_steps + evaluation_steps
    piece = max(1, PIECE_STEPS // world.n_robots)
    _check_stop()
    if steps <= piece:
        return world.run_slot(genomes, recovery_steps, evaluation_steps)
    fitness = np.zeros(world.n_robots)
    for start in range(0, steps, piece):
        stop = min(start + piece, steps)
        fitness = world.run_slot_part(genomes, recovery_steps, start, stop, fitness)
        _check_stop()
    return fitness
