"""Fixtures for every test folder."""

import gc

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
