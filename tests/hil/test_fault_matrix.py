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


def faulted_run(folder, settings, fault, target, command):
    def start():
        return SpawnTransport(command, cwd=str(folder))

    link = LineFault(start, fault, target)
    try:
        host = HilHost(
            link, settings, timeout=0.3, retries=3, hello_timeout=1.0, warn=lambda m: None
        )
        return host.run(), link
    finally:
        link.close()


def kind(line):
    return line.split(b"*")[0].split(b" ")[0]


def nth_of_its_kind(lines, k):
    """The line at position `k` (from 1) of `lines` as (its type, which of that type): a
    position that stays put when a slow boot adds a HELLO (an answer to the host's probe)."""
    kinds = [kind(line) for line in lines[:k]]
    return kinds[-1], kinds.count(kinds[-1])


def at(wanted):
    """LineFault's target: the line that is `wanted` (nth_of_its_kind), just read."""
    return lambda seen: nth_of_its_kind(seen, len(seen)) == wanted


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
    clean, link = faulted_run(folder, SHORT, "none", None, command)
    assert summary(clean) == expected
    lines = link.seen
    assert len(lines) >= 16 and len(clean.hall_of_fame) == 2
    wrong = []
    for k in range(1, len(lines) + 1):
        wanted = nth_of_its_kind(lines, k)
        result, faulted = faulted_run(folder, SHORT, fault, at(wanted), command)
        assert faulted.done, f"{wanted} never came"
        if summary(result) != expected:
            wrong.append(wanted)
        if fault == "reset" and wanted[0] in (b"READY", b"OUT", b"END", b"HOF"):
            assert result.resets >= 1, f"a reset after {wanted} unseen"
    assert wrong == [], f"{fault} at {wrong}: a result other than the uninterrupted run's"
