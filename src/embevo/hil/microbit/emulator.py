"""The micro:bit's hex in QEMU's `-M microbit` machine (Debian `qemu-system-arm`).

QEMU boots the real BBC micro:bit v1 firmware with its UART on QEMU's standard input and
output, so that `embevo hil` can spawn it as a board (`embevo hil --board microbit
--emulate`). QEMU runs the firmware as fast as it translates it: its speed says nothing of
a real micro:bit's.
"""

from __future__ import annotations

from pathlib import Path

QEMU = "qemu-system-arm"
# The emulated clock counts instructions and skips the time the board waits (sleep=off):
# the firmware's display scrolls the error of a board just flashed for some 20 s of its
# clock before its REPL answers (link.py installs the board's files there).
ICOUNT = ("-icount", "shift=auto,sleep=off")


def qemu_command(hex_path: str | Path, *, monitor: str | Path | None = None) -> list[str]:
    """The command that runs `hex_path` on an emulated micro:bit; `monitor`: a Unix socket
    for QEMU's monitor (e.g. its `system_reset`), none by default."""
    return [
        QEMU,
        "-M",
        "microbit",
        "-device",
        f"loader,file={hex_path}",
        "-nographic",
        "-serial",
        "stdio",
        "-display",
        "none",
        "-monitor",
        f"unix:{monitor},server=on,wait=off" if monitor else "none",
        *ICOUNT,
    ]
