"""The fault matrix of protocol v4 on the generic MicroPython board (the unix port): for a
short run, every line the board sends, at its position, dropped, sent twice, corrupted,
swapped with the next, or followed by a reset of the board. Every case must end as the
uninterrupted run: the same slots, events, champion and hall of fame."""

import pytest
from fault_proxy import LINE_FAULTS, LineFault
from hil_helpers import BOARD_HEAP_KB, MICROPYTHON, needs_micropython

from embevo.hil.firmware import write_bundle
from embevo.hil.host import HilHost, HilSettings, SpawnTransport, run_in_process

# 3 slots of 1 + 1 steps, a hall of fame of 2: 17 lines from the board (its HELLO at boot
# and its answer to the host's, READY, 7 OUT, 3 END, 2 HOF, FINAL, CLOSED).
SHORT = HilSettings(slots=3, recovery_steps=1, evaluation_steps=1, hall_of_fame_size=2, seed=4)


def summary(result):
    return (result.trace(), result.champion, result.champion_fitness, result.hall_of_fame)


def faulted_run(folder, settings, fault, k, command):
    def start():
        return SpawnTransport(command, cwd=str(folder))

    link = LineFault(start, fault, k)
    try:
        host = HilHost(
            link, settings, timeout=0.3, retries=3, hello_timeout=1.0, warn=lambda m: None
        )
        return host.run(), link.lines
    finally:
        link.close()


@pytest.fixture(scope="module")
def micropython_board(tmp_path_factory):
    folder = tmp_path_factory.mktemp("matrix")
    write_bundle(folder, mpy=True)
    return folder, [str(MICROPYTHON), "-X", f"heapsize={BOARD_HEAP_KB}k", "main.py"]


@needs_micropython
@pytest.mark.parametrize("fault", LINE_FAULTS)
def test_every_line_faulted_at_every_position_ends_as_the_uninterrupted_run(
    micropython_board, fault
):
    folder, command = micropython_board
    expected = summary(run_in_process(SHORT))
    clean, lines = faulted_run(folder, SHORT, "none", 0, command)
    assert summary(clean) == expected
    assert lines >= 16 and len(clean.hall_of_fame) == 2
    wrong = []
    for k in range(1, lines + 1):
        result, read = faulted_run(folder, SHORT, fault, k, command)
        assert read >= k  # the faulted line came
        if summary(result) != expected:
            wrong.append(k)
        if fault == "reset" and 3 <= k < lines - 1:  # (after READY, before FINAL)
            assert result.resets >= 1, f"reset after line {k} unseen"
    assert wrong == [], f"{fault} at lines {wrong}: a result other than the uninterrupted run's"
