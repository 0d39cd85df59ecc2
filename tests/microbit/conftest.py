"""Fixtures of the micro:bit tests (the helpers are in mb_helpers.py)."""

import pytest
from mb_helpers import board_folder, run_board


@pytest.fixture
def board(tmp_path):
    """The readable board program in a fresh folder."""
    return board_folder(tmp_path / "board", minified=False)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An unfaulted run of the readable board on CPython."""
    return run_board(board_folder(tmp_path_factory.mktemp("ref"), minified=False))[0]
