"""Faults on the HIL line: each is told apart, none crashes the host, and after a board
reset the run goes on from the board's checkpoint and ends as an uninterrupted run."""

import sys
from pathlib import Path

import pytest
from hil_helpers import SETTINGS, needs_micropython

from embevo.hil.host import HilHost, SpawnTransport
from embevo.hil.protocol import BoardTimeout, ProtocolError

PROXY = Path(__file__).resolve().parent / "fault_proxy.py"


def run_with_fault(board, fault, step, timeout=2.0, retries=3):
    folder, argv = board
    command = [sys.executable, str(PROXY), fault, str(step), "--"] + argv
    transport = SpawnTransport(command, cwd=str(folder))
    warnings = []
    try:
        host = HilHost(transport, SETTINGS, timeout=timeout, retries=retries, warn=warnings.append)
        return host.run(), warnings
    finally:
        transport.close()


def assert_same_run(result, reference):
    assert result.trace() == reference.trace()
    assert result.champion == reference.champion


@pytest.mark.parametrize(
    "fault,expected",
    [
        ("corrupt", "corrupted line from the board"),
        ("corrupt-host", "the board could not read the step (corrupted line)"),
        ("drop", "no answer within 2 s (a dropped line or a stalled board)"),
        ("drop-end", "dropped line: the board ended slot"),
    ],
)
def test_line_faults_are_named_and_recovered(py_board, reference, fault, expected):
    result, warnings = run_with_fault(py_board, fault, 340)  # a slot boundary
    assert_same_run(result, reference)
    assert any(w.startswith("step 340") and expected in w for w in warnings), warnings


def test_a_stalled_board_is_a_clear_timeout(py_board):
    with pytest.raises(BoardTimeout, match="step 250: the board stalled") as info:
        run_with_fault(py_board, "stall", 250, timeout=1.0, retries=2)
    assert isinstance(info.value, ProtocolError)
    assert "gave up after 2 retries" in str(info.value)


def test_a_board_killed_and_restarted_resumes_from_its_checkpoint(py_board, reference):
    result, warnings = run_with_fault(py_board, "kill", 437)  # mid-slot
    assert_same_run(result, reference)
    assert result.resets == 1
    assert any("step 437: the board has reset" in w for w in warnings), warnings


@needs_micropython
def test_a_micropython_board_killed_and_restarted_resumes(mpy_board, reference):
    result, warnings = run_with_fault(mpy_board, "kill", 555)
    assert_same_run(result, reference)
    assert result.resets == 1


@needs_micropython
def test_a_corrupted_line_from_a_micropython_board(mpy_board, reference):
    result, warnings = run_with_fault(mpy_board, "corrupt-host", 101)
    assert_same_run(result, reference)
    assert any("corrupted line" in w for w in warnings), warnings


def test_a_board_that_reset_after_journaling_an_unreported_slot(py_board, reference):
    # Step 340 closes slot 33. The board journals it, but its END never reaches the host:
    # the host resumes at slot 33, and the board drops that slot from its journal.
    result, warnings = run_with_fault(py_board, "kill-after-end", 340)
    assert_same_run(result, reference)
    assert result.resets == 1
    assert any("resuming at slot 33, the first one not logged" in w for w in warnings), warnings
