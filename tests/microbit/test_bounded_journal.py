"""The micro:bit board's bounded journal on CPython (the stand-in `microbit` module): the
snapshots that the link has the board take (a re-INIT every `snapshot_every` slots) change
nothing of the run, and a board killed after a snapshot resumes from it (the snapshot, then
the log of the slots since) with the uninterrupted run's result."""

import dataclasses

import pytest
from mb_helpers import SETTINGS, board_folder, run_board

LONG = dataclasses.replace(SETTINGS, slots=64, recovery_steps=1, evaluation_steps=1)
LONG = dataclasses.replace(LONG, params={"restart_after": 3})
EVERY = 8  # slots between snapshots


@pytest.fixture(scope="module")
def unsnapshotted(tmp_path_factory):
    """The run with no snapshot but at its INIT (the readable board)."""
    folder = board_folder(tmp_path_factory.mktemp("ref"), minified=False)
    return run_board(folder, LONG, snapshots=10**9)


def test_snapshots_change_nothing_of_the_run(tmp_path, unsnapshotted):
    # (the program as minified into the hex, against the readable one)
    result, warnings, link = run_board(board_folder(tmp_path, minified=True), LONG, snapshots=EVERY)
    assert link.snapshots == LONG.slots // EVERY - 1  # (the last slot's comes with no STEP)
    assert result.trace() == unsnapshotted[0].trace()
    assert result.champion == unsnapshotted[0].champion
    assert result.hall_of_fame == unsnapshotted[0].hall_of_fame
    assert warnings == [] and unsnapshotted[2].snapshots == 0


@pytest.mark.parametrize(
    "fault,step", [("kill", 2 * 5 * EVERY + 5), ("kill-after-end", 2 * 6 * EVERY)]
)
def test_a_board_killed_after_a_snapshot_resumes_from_it(board, unsnapshotted, fault, step):
    result, warnings, _ = run_board(board, LONG, fault=fault, step=step, snapshots=EVERY)
    assert result.resets == 1, warnings
    assert result.trace() == unsnapshotted[0].trace()
    assert result.champion == unsnapshotted[0].champion
    assert result.hall_of_fame == unsnapshotted[0].hall_of_fame
