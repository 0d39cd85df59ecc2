"""install.py, the board's installer, on CPython: it copies the files that follow main.py
in the hex's script region into the filesystem (here the current folder), and the board
then runs from them."""

import shutil
import subprocess
import sys

import pytest
from mb_helpers import STANDIN, run_board

from embevo.errors import EmbevoError
from embevo.hil.microbit.firmware import (
    ENTRY,
    INSTALL,
    board_files,
    board_region,
    board_script,
    script_region,
)


def test_install_py_copies_the_board_files_and_the_board_runs_from_them(tmp_path):
    folder = tmp_path / "board"
    folder.mkdir()
    (folder / "script_region.bin").write_bytes(board_region())
    shutil.copyfile(STANDIN, folder / "microbit.py")
    shutil.copyfile(STANDIN.with_name("machine.py"), folder / "machine.py")
    done = subprocess.run([sys.executable, "-c", INSTALL], cwd=folder, capture_output=True)
    assert done.returncode == 0, done.stderr.decode()
    installed = {p.name: p.read_text() for p in folder.iterdir() if len(p.name) == 1}
    assert installed == board_files()
    (folder / ENTRY).write_text(board_script())
    result, warnings, _ = run_board(folder)
    assert len(result.slots) == 24 and not warnings


def test_a_board_program_too_big_for_the_script_region_is_refused():
    with pytest.raises(EmbevoError, match="does not fit the micro:bit's script region"):
        script_region(b"x", {"a": b"y" * 9000}, b"")
    with pytest.raises(EmbevoError, match="512 for the installer"):
        script_region(b"x", {}, b"y" * 600)
