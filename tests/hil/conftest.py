"""Fixtures of the HIL tests (the shared helpers are in hil_helpers.py)."""

from hil_helpers import mpy_board, py_board, reference  # noqa: F401
