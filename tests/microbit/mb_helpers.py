"""Shared helpers of the micro:bit tests: the board program in a folder, run on CPython."""

import shutil
import sys
from pathlib import Path

from embevo.hil.host import HilHost, HilSettings, SpawnTransport
from embevo.hil.microbit.firmware import BOARD, ENTRY, board_files, board_script
from embevo.hil.microbit.link import CompactLink

STANDIN = Path(__file__).resolve().parent / "standin" / "microbit.py"
PROXY = Path(__file__).resolve().parent.parent / "hil" / "fault_proxy.py"
# Short slots: 24 slots in about 96 control steps.
SETTINGS = HilSettings(slots=24, recovery_steps=2, evaluation_steps=2, hall_of_fame_size=4)


def board_folder(folder: Path, *, minified: bool) -> Path:
    """The board program's modules (as in the hex if `minified`) and the stand-in
    `microbit` module in `folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in board_files(minified=minified).items():
        (folder / name).write_text(text)
    if minified:
        (folder / ENTRY).write_text(board_script())
    else:
        shutil.copyfile(BOARD / ENTRY, folder / ENTRY)
    shutil.copyfile(STANDIN, folder / "microbit.py")
    return folder


def run_board(folder: Path, settings=SETTINGS, fault=None, step=0, timeout=2.0, snapshots=None):
    """A HIL run against the board in `folder` on CPython (through the fault proxy if
    `fault`; `snapshots`: the link's snapshot period, in slots); returns (result,
    warnings, link)."""
    argv = [sys.executable, str(folder / ENTRY)]
    if fault:
        argv = [sys.executable, str(PROXY), fault, str(step), "--", *argv]
    link = CompactLink(SpawnTransport(argv, cwd=str(folder)))
    link.snapshot_every = snapshots or link.snapshot_every
    warnings: list[str] = []
    try:
        result = HilHost(link, settings, timeout=timeout, warn=warnings.append).run()
    finally:
        link.close()
    return result, warnings, link
