"""A stand-in for the micro:bit's `machine` module: install.py on CPython.

`mem8` reads the hex's script region (from 0x3E000) from the file script_region.bin in
the current folder, and the filesystem's spare page as marked, as on a flashed micro:bit
(so install.py erases nothing: there is no `mem32`); `reset()` ends the process (the test
then boots the board as a new one).
"""

import sys
from pathlib import Path

SCRIPT_REGION = 0x3E000
FILESYSTEM = 0x38C00  # its first page (the filesystem's flash is not the stand-in's)
SPARE_PAGE = 0x3D800  # the last page of the filesystem, until it compacts
_region = Path("script_region.bin").read_bytes()


class _Mem8:
    def __getitem__(self, address):
        if address == SPARE_PAGE:
            return 0xFD  # the firmware's mark of the filesystem's spare page
        if FILESYSTEM <= address < SCRIPT_REGION:
            return 0xFF
        if not SCRIPT_REGION <= address < SCRIPT_REGION + len(_region):
            raise ValueError(f"no stand-in flash at {address:#x}")
        return _region[address - SCRIPT_REGION]


mem8 = _Mem8()


def reset():
    sys.exit(0)
