"""Fixtures for every test folder."""

import gc
from pathlib import Path

import pytest


@pytest.fixture
def frozen_heap():
    """The test process's objects frozen out of the collector's scans meanwhile.

    Why: the board programs call gc.collect() often (for a board's small heap); run inside
    a test process holding numba, Ray and matplotlib, each call scans all of their objects
    (up to a second on a loaded machine). Frozen, the scans see the objects made since, as on
    a board: the programs run unchanged."""
    gc.collect()
    gc.freeze()
    yield
    gc.unfreeze()


# The suite's longest files (seconds on 2 shared cores), started first: `--dist loadfile`
# hands each worker one file at a time, and a long file started last would keep one worker
# busy while the other idles. The micro:bit's QEMU files need no simulator kernel, so they
# run beside the files that compile kernels.
FIRST = [
    "microbit/test_long_run.py",
    "sim/test_controllers.py",
    "microbit/test_qemu.py",
    "sim/test_sim_kernels.py",
    "experiment/test_survivors.py",  # makes the session's reproduce (experiment/conftest.py)
    "experiment/test_integrity.py",
    "experiment/test_sweep.py",
    "experiment/test_task_runs.py",
    "experiment/test_runs.py",
    "experiment/test_ray_backend.py",
    "experiment/test_algorithms.py",
    "thymio/test_thymio_playground.py",
    "experiment/test_reproduce_options.py",
    "microbit/test_qemu_faults.py",
    "microbit/test_emulate.py",
    "fuzz/test_input_fuzz.py",
    "sim/test_sim_objects.py",
    "experiment/test_templates.py",
    "hil/test_fault_matrix.py",
    "analysis/test_report_partial.py",
]


def pytest_configure(config: pytest.Config) -> None:
    """Files go to the workers in the order of the collection below (pytest-xdist would
    otherwise start with the files of the most tests, leaving the long one-test files for
    last)."""
    if hasattr(config.option, "loadscopereorder"):
        config.option.loadscopereorder = False


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The files of FIRST first, in its order; then the others as collected."""
    here = Path(__file__).parent
    rank = {str(here / name): k for k, name in enumerate(FIRST)}
    items.sort(key=lambda item: rank.get(str(item.path), len(FIRST)))
