"""(mu+1)-online, mEDEA and the island hook under MicroPython: the same gates as the core's."""

import pytest

from test_micropython import (  # noqa: F401  (`board` is a fixture)
    MPY_CROSS,
    assert_same_run,
    board,
    needs_micropython,
    needs_mpy_cross,
    run_cpython,
    run_micropython,
)

# The smallest heaps at which population_run.py passes (4 KB steps, measured by bisection
# with this file's make_board): three mEDEA robots, two islands and a (mu+1) in one process.
HEAP_KB = {"mpy": 56, "py": 80}


@needs_micropython
@needs_mpy_cross
@pytest.mark.parametrize("kind", ["mpy", "py"])
def test_population_algorithms_are_bit_identical_on_micropython(board, kind):  # noqa: F811
    expected = run_cpython("population_run.py")
    assert "mu champion" in expected and "island champion" in expected
    assert_same_run(run_micropython(board(kind), "population_run.py", HEAP_KB[kind]), expected)


@needs_micropython
@needs_mpy_cross
@pytest.mark.parametrize("kind", ["mpy", "py"])
def test_mlp_and_elman_are_bit_identical_on_micropython(board, kind):  # noqa: F811
    expected = run_cpython("networks_run.py")
    assert expected.count("\n") == 3 * 3 * 20
    assert_same_run(run_micropython(board(kind), "networks_run.py", 64), expected)
