"""The micro:bit board program on CPython (with the stand-in `microbit` module): a HIL run
over the micro:bit protocol (mb3), the program as minified into the hex, and the faults of a generic board."""

import pytest
from mb_helpers import board_folder, run_board


def test_the_board_namespace_fits_its_table_of_53_names():
    # MicroPython grows a dict only when it is full, to the next size of 53, 97, ...: 52
    # names of the board's and __name__ fit the 53 slots that names.py makes at boot
    from embevo.hil.microbit.firmware import BOARD, ENTRY, MODULES, board_globals

    sources = {name: (BOARD / name).read_text() for name in (ENTRY, *MODULES)}
    names = board_globals(sources)
    assert {"champion", "hall", "main", "step"} <= names
    assert len(names) + 1 <= 53


def test_a_hil_run_over_protocol_3(reference):
    assert [r.slot for r in reference.slots] == list(range(24))
    assert {r.kind for r in reference.slots} <= {"initial", "reevaluation", "challenger"}
    assert {r.event for r in reference.slots} <= {
        "initial",
        "adopted",
        "rejected",
        "reevaluated",
        "restart",
    }
    assert reference.slots[0].event == "initial"
    assert 1 <= len(reference.hall_of_fame) <= 4
    assert len(reference.champion) == 18
    scores = [entry["score"] for entry in reference.hall_of_fame]
    assert scores == sorted(scores, reverse=True)


def test_the_minified_program_runs_as_the_readable_one(tmp_path, reference):
    result, warnings, _ = run_board(board_folder(tmp_path, minified=True))
    assert result.trace() == reference.trace()
    assert result.champion == reference.champion
    assert result.hall_of_fame == reference.hall_of_fame
    assert warnings == []


@pytest.mark.parametrize(
    "fault,expected",
    [
        ("corrupt", "corrupted line from the board"),
        ("corrupt-host", "the board could not read the step (corrupted line)"),
        ("drop", "no answer within 0.5 s (a dropped line or a stalled board)"),
        ("drop-end", "dropped line: the board ended slot"),
    ],
)
def test_line_faults_are_named_as_for_a_generic_board(board, reference, fault, expected):
    result, warnings, _ = run_board(board, fault=fault, step=60, timeout=0.5)  # a boundary
    assert result.trace() == reference.trace()
    assert result.champion == reference.champion
    assert any(w.startswith("step 60") and expected in w for w in warnings), warnings


def test_a_stalled_board_is_a_clear_timeout(board):
    from embevo.hil.protocol import BoardTimeout

    with pytest.raises(BoardTimeout, match="step 50: the board stalled"):
        run_board(board, fault="stall", step=50, timeout=0.2)


@pytest.mark.parametrize("fault", ["kill", "kill-after-end"])
def test_a_reset_board_resumes_from_its_journal(board, reference, fault):
    result, warnings, _ = run_board(board, fault=fault, step=77)
    assert result.trace() == reference.trace()
    assert result.champion == reference.champion
    assert result.hall_of_fame == reference.hall_of_fame
    assert result.resets == 1
    assert any("the board has reset" in w for w in warnings), warnings
