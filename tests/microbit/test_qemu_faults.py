"""A sample of protocol v4's fault matrix on the emulated micro:bit (QEMU; the whole matrix
runs on the generic MicroPython board: tests/hil/test_fault_matrix.py). One QEMU serves
every case in turn: the board's lines (mb3, as the link reads them) of a short run, each
picked line dropped, sent twice, corrupted, swapped with the next, or followed by a reset
(QEMU's system_reset: the flash keeps the journal). Every case must end as the
uninterrupted run on the same board."""

import sys
from pathlib import Path

import pytest
from test_qemu import _monitor, hex_file, needs_qemu  # noqa: F401 (hex_file: a fixture)

from embevo.hil.host import HilHost, HilSettings, SpawnTransport, Transport
from embevo.hil.microbit.emulator import qemu_command
from embevo.hil.microbit.link import CompactLink, parse

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "hil"))
from fault_proxy import LineFault  # noqa: E402

SHORT = HilSettings(slots=4, recovery_steps=1, evaluation_steps=1, hall_of_fame_size=2, seed=8)
# (fault, the line it hits: its mb3 type and which of that type, from 0)
# The lines the link changes (HOF) and resets; the rest of the matrix, lines that the link
# passes through as the generic board's, is left to the generic board's test (a lost or
# corrupted FINAL costs the wait for it: 8 s here), and so is a reset after a mid-run END
# (a reboot costs some 5 s of the suite's time here).
SAMPLE = [
    ("reset", "READY", 0),  # the host's first STEP reaches a board without a run
    ("drop", "HOF", 0),
    ("duplicate", "HOF", 0),
    ("reorder", "HOF", 0),
    ("reset", "HOF", 0),  # in the middle of the answer to FINISH
]


class Kept(Transport):
    """The shared QEMU's line, which a run's end does not close."""

    def __init__(self, inner):
        self.inner, self.description = inner, inner.description

    def write(self, data):
        self.inner.write(data)

    def readline(self, timeout):
        return self.inner.readline(timeout)


def summary(result):
    return (result.trace(), result.champion, result.champion_fitness, result.hall_of_fame)


@needs_qemu
@pytest.mark.slow
def test_a_sample_of_line_faults_on_the_emulated_micro_bit(hex_file, tmp_path):  # noqa: F811
    monitor = tmp_path / "monitor.sock"
    spawn = SpawnTransport(qemu_command(hex_file, monitor=monitor))

    def reset(board):
        while not spawn.lines.empty():  # what the board sent after the line: lost
            spawn.lines.get_nowait()
        _monitor(monitor, "system_reset")
        return board

    def run(fault, k):
        link = LineFault(lambda: Kept(spawn), fault, k, reset=reset)
        host = HilHost(
            CompactLink(link), SHORT, timeout=3.0, hello_timeout=8.0, warn=lambda m: None
        )
        return host.run(), link

    try:
        CompactLink(Kept(spawn)).readline(60.0)  # the first boot installs the board's files
        clean, _ = run("none", 0)
        assert len(clean.hall_of_fame) == 2
        wrong = []
        for fault, kind, nth in SAMPLE:

            def target(seen, kind=kind, nth=nth):  # the nth line of that kind, just read
                kinds = [(parse(line) or ["-"])[0] for line in seen]
                return kinds[-1] == kind and kinds.count(kind) == nth + 1

            result, link = run(fault, target)
            assert link.done, (fault, kind, nth)  # the faulted line came
            if summary(result) != summary(clean):
                wrong.append((fault, kind, nth))
        assert wrong == []
    finally:
        spawn.proc.kill()
        spawn.proc.wait()
