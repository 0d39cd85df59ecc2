"""HIL runs over --spawn: the board's event trace and champion equal the in-process run's."""

import pytest
from hil_helpers import SETTINGS, needs_micropython

from embevo.hil.host import HilHost, SpawnTransport
from embevo.hil.protocol import BoardClosed, BoardError


def run_board(folder, argv, **options):
    transport = SpawnTransport(argv, cwd=str(folder))
    try:
        return HilHost(transport, SETTINGS, warn=lambda message: None, **options).run()
    finally:
        transport.close()


def assert_same_run(result, reference):
    assert len(result.slots) == SETTINGS.slots
    assert result.trace() == reference.trace()
    assert [r.sigma for r in result.slots] == [r.sigma for r in reference.slots]
    assert result.champion == reference.champion
    assert result.champion_fitness == reference.champion_fitness
    assert result.hall_of_fame == reference.hall_of_fame and len(result.hall_of_fame) > 0


def test_cpython_board_gives_the_in_process_run(py_board, reference):
    folder, argv = py_board
    result = run_board(folder, argv)
    assert_same_run(result, reference)
    assert result.warnings == [] and result.resets == 0
    assert not (folder / "hil_journal.txt").exists()  # CLOSE, after FINISH, removes the journal


@needs_micropython
def test_micropython_board_gives_the_in_process_run(mpy_board, reference):
    folder, argv = mpy_board
    result = run_board(folder, argv)
    assert_same_run(result, reference)
    assert result.warnings == []
    print(f"MicroPython board: {result.steps_per_second:.0f} control steps per second")


def test_a_noisy_robot_gives_the_noisy_in_process_run(py_board, reference):
    import dataclasses

    from embevo.hil.host import run_in_process

    noisy = dataclasses.replace(SETTINGS, slots=30, sensor_noise=0.05, motor_noise=0.05)
    folder, argv = py_board
    transport = SpawnTransport(argv, cwd=str(folder))
    try:
        result = HilHost(transport, noisy, warn=lambda message: None).run()
    finally:
        transport.close()
    expected = run_in_process(noisy)
    assert result.trace() == expected.trace() and result.champion == expected.champion
    # The noise reaches the robot: the run is not the noiseless one.
    assert result.trace() != reference.trace()[:30]


@needs_micropython
@pytest.mark.xfail(
    raises=(BoardError, BoardClosed),  # MemoryError on the board, at boot or later
    strict=True,
    reason="the issue's 32 KB board heap: the board needs 38 KB on the 64-bit unix port (its"
    " code alone is 25.8 KB once booted); strict, so that the day it fits this test says so",
)
def test_micropython_board_in_a_32_kb_heap(mpy_board, reference):
    from hil_helpers import MICROPYTHON

    folder, _ = mpy_board
    try:
        result = run_board(folder, [str(MICROPYTHON), "-X", "heapsize=32k", "main.py"])
    except (BoardError, BoardClosed) as error:
        # Where the heap runs out depends on timing (at boot: the board exits; later: it
        # answers ERR); any other failure is a real one, not this expected failure.
        assert "memory" in str(error).lower(), f"not an out-of-heap failure: {error}"
        raise
    assert_same_run(result, reference)
