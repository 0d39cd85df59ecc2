"""`embevo hil --port`, the command for a real micro:bit, against QEMU's micro:bit on a
pseudo-terminal (`-serial pty`): the same serial-port path (pyserial, 115200 baud, a board
that booted before the host opened the line) as a micro:bit's USB serial device. Skipped
without qemu-system-arm."""

import re
import subprocess
import time

import pytest
from test_qemu import QEMU, hex_file, needs_qemu  # noqa: F401 (hex_file: a fixture)

from embevo.cli.main import main
from embevo.experiment.store import Store
from embevo.hil.microbit.emulator import ICOUNT

SLOTS = 6


@pytest.fixture
def board_on_a_pty(hex_file):  # noqa: F811
    """The pseudo-terminal of a QEMU micro:bit running the hex (QEMU killed at the end)."""
    command = [QEMU, "-M", "microbit", "-device", f"loader,file={hex_file}", "-nographic"]
    command += ["-serial", "pty", "-display", "none", "-monitor", "none", *ICOUNT]
    qemu = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        said = qemu.stdout.readline()  # "char device redirected to /dev/pts/N (label serial0)"
        found = re.search(r"/dev/pts/\d+", said)
        assert found, f"QEMU did not say its pty: {said!r}"
        # the board boots and says to nobody that it has no files yet (a micro:bit just
        # flashed): the host finds it at its REPL and installs them
        time.sleep(1.5)
        yield found.group(0)
    finally:
        qemu.kill()
        qemu.wait()


@needs_qemu
def test_hil_over_a_serial_port_runs_and_logs_the_micro_bits_run(board_on_a_pty, tmp_path, capsys):
    out = tmp_path / "run"
    args = ["hil", "--port", board_on_a_pty, "--slots", str(SLOTS), "--out", str(out)]
    code = main([*args, "--evaluation-steps", "3", "--recovery-steps", "3", "--quiet"])
    printed = capsys.readouterr()
    assert code == 0, printed.err
    heap = re.search(r"smallest free heap: (\d+) bytes", printed.out)
    assert heap and int(heap.group(1)) > 1000, printed.out
    with Store(out) as store:
        (run,) = store.runs()
        assert run["finished"] and run["slots_done"] == SLOTS
        assert [row[1] for row in store.slot_rows(run["run_id"])] == list(range(SLOTS))
