"""The micro:bit's hex in QEMU's `-M microbit` machine (Debian `qemu-system-arm`).

QEMU boots the real BBC micro:bit v1 firmware with its UART on QEMU's standard input and
output, so that `embevo hil` can spawn it as a board (`embevo hil --board microbit
--emulate`). QEMU runs the firmware as fast as it translates it: its speed says nothing of
a real micro:bit's.

`EmulatedMicrobit` is that board as a transport. Its flash outlives its QEMU process: after
every slot's END (the board journals a slot before it says END) it saves the flash that
the hex does not hold (the firmware's filesystem, with the board's journal) to an image
file, and a later QEMU starts with that image written back, so that `--resume` after a
killed host goes on where the board was. It leaves no file but that image: QEMU reads the
hex from an anonymous file and speaks its monitor (QMP) and, to restore the image, its
GDB stub over socket pairs; and QEMU dies with the process that started it.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
from pathlib import Path
from typing import Any

from embevo.errors import EmbevoError
from embevo.experiment.lifecycle import child_dies_with_us
from embevo.hil.microbit.firmware import SCRIPT_REGION
from embevo.hil.transports import SpawnTransport

QEMU = "qemu-system-arm"
# The emulated clock counts instructions and skips the time the board waits (sleep=off):
# the firmware's display scrolls the error of a board just flashed for some 20 s of its
# clock before its REPL answers (link.py installs the board's files there).
ICOUNT = ("-icount", "shift=auto,sleep=off")
# The flash that the hex leaves alone: the firmware's filesystem (0x38C00, 20 pages) up to
# the script region. The hex is written again at every reset of the emulated board; this
# region is the board's own.
FILESYSTEM = 0x38C00
IMAGE_SIZE = SCRIPT_REGION - FILESYSTEM
IMAGE_NAME = "microbit-flash.bin"  # in the run's folder
MONITOR_TIMEOUT = 10.0  # seconds for an answer of QEMU's monitor or GDB stub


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


class EmulatedMicrobit(SpawnTransport):
    """QEMU's micro:bit running `hex_text`. With `image`, the board's flash is saved there
    after every END, and (`restore`) written back into this QEMU before the board boots;
    after CLOSED (the host has kept the run) the image is removed."""

    def __init__(self, hex_text: str, *, image: Path | None = None, restore: bool = False):
        self.image = image
        flash = None
        if restore:
            assert image is not None
            try:
                flash = image.read_bytes()
            except OSError as error:
                raise EmbevoError(
                    f"{image}: the emulated micro:bit's flash of this run cannot be read"
                    f" ({error.strerror}); --emulate keeps it in the run's folder"
                ) from None
            if len(flash) != IMAGE_SIZE:
                raise EmbevoError(
                    f"{image}: {len(flash)} bytes, expected {IMAGE_SIZE} (the emulated"
                    " micro:bit's flash, as --emulate saves it)"
                )
        hex_file = os.memfd_create("embevo-microbit.hex")
        ours, theirs = socket.socketpair()  # QMP
        gdb = socket.socketpair() if flash else None
        try:
            os.write(hex_file, hex_text.encode("ascii"))  # (a memfd takes it in one write)
            argv = [
                QEMU,
                "-M",
                "microbit",
                "-device",
                f"loader,file=/proc/self/fd/{hex_file}",
                "-nographic",
                "-serial",
                "stdio",
                "-display",
                "none",
                "-chardev",
                f"socket,id=qmp,fd={theirs.fileno()}",
                "-mon",
                "chardev=qmp,mode=control",
                *ICOUNT,
            ]
            fds = [hex_file, theirs.fileno()]
            if gdb:  # paused until the image is written
                argv += ["-S", "-chardev", f"socket,id=gdb,fd={gdb[1].fileno()}"]
                argv += ["-gdb", "chardev:gdb"]
                fds.append(gdb[1].fileno())
            super().__init__(argv, pass_fds=fds, preexec_fn=child_dies_with_us())
        finally:
            os.close(hex_file)
            theirs.close()
            if gdb:
                gdb[1].close()
        self.description = "the emulated micro:bit (QEMU)"
        ours.settimeout(MONITOR_TIMEOUT)
        self._qmp = ours
        self._replies = ours.makefile("rb")
        try:
            self._replies.readline()  # QMP's greeting
            self._command("qmp_capabilities")
            if gdb:
                _write_flash(gdb[0], FILESYSTEM, flash)  # and the board boots
        except BaseException:
            self.close()
            raise
        finally:
            if gdb:
                gdb[0].close()

    def _command(self, name: str, **arguments: Any) -> Any:
        """What QEMU's monitor returns for command `name` (QMP)."""
        message = {"execute": name, **({"arguments": arguments} if arguments else {})}
        try:
            self._qmp.sendall(json.dumps(message).encode() + b"\n")
            while True:
                reply = json.loads(self._replies.readline() or b"{}")
                if not reply:
                    raise OSError("QEMU closed its monitor")
                if "error" in reply:
                    raise OSError(reply["error"].get("desc", reply["error"]))
                if "return" in reply:
                    return reply["return"]
        except (OSError, ValueError) as error:
            raise EmbevoError(f"the emulated micro:bit's monitor: {name}: {error}") from None

    def monitor(self, command: str) -> str:
        """What QEMU's human monitor answers to `command` (e.g. `system_reset`)."""
        return str(self._command("human-monitor-command", **{"command-line": command}))

    def save_flash(self) -> None:
        """The board's flash (`IMAGE_SIZE` bytes from `FILESYSTEM`) to `image`, replaced
        whole (written beside it first)."""
        assert self.image is not None
        self.image.parent.mkdir(parents=True, exist_ok=True)
        part = self.image.with_name(self.image.name + ".part")
        # (the CPU's memory: QEMU's micro:bit maps its flash there, not in physical memory)
        self._command("memsave", val=FILESYSTEM, size=IMAGE_SIZE, filename=str(part.resolve()))
        os.replace(part, self.image)

    def readline(self, timeout: float) -> bytes:
        line = super().readline(timeout)
        if self.image is not None:
            said = line.lstrip(b"\x00")
            if said.startswith(b"END "):
                self.save_flash()  # before the host logs the slot
            elif said.startswith(b"CLOSED"):
                self.image.unlink(missing_ok=True)
        return line

    def close(self) -> None:
        """QEMU killed (nothing of the board is lost: its flash is saved at every END)."""
        with contextlib.suppress(OSError):
            self.proc.kill()
        self.proc.wait()
        for stream in (self.proc.stdin, self.proc.stdout, self._replies, self._qmp):
            with contextlib.suppress(OSError):
                stream.close()  # type: ignore[union-attr]


def _write_flash(gdb: socket.socket, address: int, data: bytes) -> None:
    """`data` written at `address` through QEMU's GDB stub (its writes reach the flash,
    which a loader's would not keep: QEMU writes a loader's data again at every reset),
    then the stub detached, which lets the paused machine run."""
    gdb.settimeout(MONITOR_TIMEOUT)
    try:
        for at in range(0, len(data), 1024):
            piece = data[at : at + 1024]
            _gdb_packet(gdb, b"M%x,%x:" % (address + at, len(piece)) + piece.hex().encode())
        _gdb_packet(gdb, b"D")
    except (OSError, ValueError) as error:
        raise EmbevoError(f"the emulated micro:bit's GDB stub: {error}") from None


def _gdb_packet(gdb: socket.socket, body: bytes) -> None:
    """One packet of the GDB remote protocol, answered OK."""
    gdb.sendall(b"$" + body + b"#" + b"%02x" % (sum(body) & 0xFF))
    said = b""
    while not (b"#" in said and len(said) - said.rindex(b"#") == 3):
        more = gdb.recv(256)
        if not more:
            raise OSError("QEMU closed its GDB stub")
        said += more
    gdb.sendall(b"+")
    if b"$OK#" not in said:
        raise ValueError(f"it answered {said!r}")
