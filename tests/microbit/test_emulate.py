"""`embevo hil --board microbit --emulate`: the emulated board's flash outlives its QEMU, so
that `--resume` after a killed host goes on (and gives the uninterrupted run); QEMU dies
with the host; no temporary file or folder is left. Skipped without qemu-system-arm."""

import os
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from test_qemu import needs_qemu

from embevo.cli.main import main
from embevo.errors import EmbevoError
from embevo.hil.microbit.emulator import IMAGE_NAME, IMAGE_SIZE, EmulatedMicrobit

RUN = ["--slots", "30", "--recovery-steps", "1", "--evaluation-steps", "1", "--quiet"]


def _rows(folder):
    """The run's slots and hall of fame as the database holds them."""
    db = sqlite3.connect(folder / "results.sqlite")
    try:
        slots = db.execute("SELECT * FROM slots ORDER BY slot").fetchall()
        hall = db.execute(
            "SELECT score, evaluations, adopted_at, ended_by, genome FROM hall_of_fame"
        )
        return slots, hall.fetchall()
    finally:
        db.close()


def _slots_done(folder):
    try:
        db = sqlite3.connect(folder / "results.sqlite")
        try:
            return db.execute("SELECT slots_done FROM runs").fetchone()[0]
        finally:
            db.close()
    except (sqlite3.Error, TypeError):
        return 0


def _gone(pid):
    """Whether process `pid` has ended (gone, or a zombie nobody reaped yet)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


def _leftovers():
    return {p.name for p in Path(tempfile.gettempdir()).iterdir() if "microbit" in p.name}


@needs_qemu
def test_a_killed_host_leaves_no_qemu_and_resume_goes_on(tmp_path):
    before = _leftovers()
    out = tmp_path / "run"
    command = [sys.executable, "-m", "embevo.cli.main", "hil", "--board", "microbit"]
    host = subprocess.Popen([*command, "--emulate", "--out", str(out), *RUN])
    deadline = time.monotonic() + 90
    while _slots_done(out) < 8 and host.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    children = Path(f"/proc/{host.pid}/task/{host.pid}/children").read_text().split()
    assert host.poll() is None and children, "the run ended before it could be killed"
    os.kill(host.pid, signal.SIGKILL)
    host.wait()
    deadline = time.monotonic() + 2.0
    while not all(_gone(int(pid)) for pid in children) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert all(_gone(int(pid)) for pid in children), "QEMU outlived its host"
    assert (out / IMAGE_NAME).stat().st_size == IMAGE_SIZE
    logged = _slots_done(out)
    assert 8 <= logged < 30
    # a new QEMU, the flash written back: the board resumes where the host was
    resumed = ["hil", "--board", "microbit", "--emulate", "--resume", str(out), "--quiet"]
    assert main(resumed) == 0
    reference = tmp_path / "reference"
    assert main(["hil", "--board", "microbit", "--emulate", "--out", str(reference), *RUN]) == 0
    assert _rows(out) == _rows(reference)
    assert not (out / IMAGE_NAME).exists()  # the run is kept: the board's flash is not
    assert _leftovers() == before


def test_a_resume_without_the_boards_flash_says_so(tmp_path):
    with pytest.raises(EmbevoError, match=f"{IMAGE_NAME}: the emulated micro:bit's flash"):
        EmulatedMicrobit("", image=tmp_path / IMAGE_NAME, restore=True)
    (tmp_path / IMAGE_NAME).write_bytes(b"\xff" * 100)
    with pytest.raises(EmbevoError, match=f"100 bytes, expected {IMAGE_SIZE}"):
        EmulatedMicrobit("", image=tmp_path / IMAGE_NAME, restore=True)
