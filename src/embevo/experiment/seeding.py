"""Seeds of the runs, spawned from the root seed so that no result depends on grouping.

Each stream is a numpy SeedSequence keyed by (what, algorithm label, run index, ...), so a
run's seeds depend only on the root seed, its algorithm's label and its index: never on
the number of processes, the backend, the batch it is stepped in, or a resume.
"""

from __future__ import annotations

import zlib

import numpy as np

ALGORITHM_STREAM = 0
START_POSE_STREAM = 1
NOISE_STREAM = 2
VALIDATION_STREAM = 3
VALIDATION_POSE_STREAM = 4  # the free start poses of a named validation (random:K)


def _label_key(label: str) -> int:
    return zlib.crc32(label.encode())


def run_sequence(
    root: int, stream: int, label: str, run_index: int, *more: int
) -> np.random.SeedSequence:
    return np.random.SeedSequence(root, spawn_key=(stream, _label_key(label), run_index, *more))


def algorithm_seed(root: int, label: str, run_index: int) -> int:
    """A 64-bit seed for the run's on-board generator."""
    return int(
        run_sequence(root, ALGORITHM_STREAM, label, run_index).generate_state(1, np.uint64)[0]
    )


def start_pose_rng(root: int, label: str, run_index: int) -> np.random.Generator:
    return np.random.default_rng(run_sequence(root, START_POSE_STREAM, label, run_index))


def noise_sequence(root: int, label: str, run_index: int) -> np.random.SeedSequence:
    """The sensor and motor noise of one run (its state then travels in the checkpoints)."""
    return run_sequence(root, NOISE_STREAM, label, run_index)
