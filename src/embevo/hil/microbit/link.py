"""The micro:bit's compact HIL protocol (mb3) behind the host's protocol.

`CompactLink(transport)` wraps any `Transport`. Until the board says ``HELLO mb3`` it passes
every line through unchanged, so a generic board works as before; from then on it
translates: the host's INIT, STEP, FINISH, CLOSE and HELLO lines into mb3 lines of at
most `MAX_TO_BOARD` bytes (the micro:bit's UART buffer), and the board's lines back into
the host's protocol for `HilHost`. A line from the board that fails the mb3 check is
handed on as a line that fails the host's checksum, so the host names every
fault as it does for a generic board. The board's free heap, which it reports in HELLO,
READY, END and FINAL, is kept: `min_free_heap`.

A micro:bit just flashed has no files yet (`embevo.hil.microbit.firmware`): its main.py
stops at the first one and the firmware's REPL answers instead. Seeing that before HELLO,
the link types `firmware.INSTALL` at the REPL, which copies the board's files from the
hex into its filesystem and resets it (at most `MAX_INSTALLS` times a link).
"""

from __future__ import annotations

import binascii
import contextlib
import struct
import time

import numpy as np

from embevo.hil import protocol as P
from embevo.hil.microbit.firmware import INSTALL
from embevo.hil.protocol import BoardTimeout
from embevo.hil.transports import Transport
from embevo.parameters import CONTROLLER_KEYS, RECOVERY, TOP_LEVEL, defaults

VERSION = "mb3"  # the micro:bit protocol's own version, beside the host's (PROTOCOL_VERSION)
PRIME = 4294967291  # 2**32 - 5: a line's check is its payload, little-endian, modulo PRIME
MAX_TO_BOARD = 63  # bytes, newline included
SETTLE = 1.5  # seconds the first mb3 line waits (CompactLink.write)
KINDS = {"i": "initial", "e": "reevaluation", "c": "challenger"}
EVENTS = {"i": "initial", "a": "adopted", "r": "rejected", "e": "reevaluated", "s": "restart"}
ENDS = {"r": "replaced", "s": "restart", "n": "end"}
# The board's NAK and ERR codes (a message's text would take the board's heap), spelled
# out for the host: {} is the number that follows the code.
REPLIES = {
    ("NAK", "c"): "corrupted line",
    ("NAK", "s"): "expected step {}",
    ("NAK", "u"): "unknown message",
    ("ERR", "v"): f"protocol version mismatch: this board speaks {VERSION}",
    ("ERR", "r"): "cannot resume at slot {}: no journal of this run holds it",
}
# The board's error when its flash is full (errno 28, ENOSPC): its journal takes a few KB
# of its filesystem (a log of at most SNAPSHOT_EVERY slots and two snapshots, each in two
# files), so other files on the board took the room.
FLASH_FULL = (
    "its flash is full (OSError 28): the micro:bit's filesystem has no room for its"
    " journal (a few KB); remove the other files on it, or flash it again"
)
# The largest hall of fame the board keeps: its entries are made at INIT, where the board
# also compiles the overlays that restore and take a snapshot (measured on QEMU: with 4,
# 2,112 bytes of heap free during a run, and every INIT of a 1,300-slot run compiles;
# with 6 to 8 an INIT after a snapshot runs out of heap, with 5 it is at the edge).
MAX_HALL = 4
# A board just flashed: its main.py stops at its first file, the firmware scrolls the error
# on its display (some 20 s on its clock), then its REPL starts (the banner's last line, then
# its prompt), which echoes what it is sent after the prompt.
MISSING = b"OSError: file not found"
BANNER = b'Type "help()" for more information.'
PROMPT = b">>> "
MAX_INSTALLS = 2
# Every SNAPSHOT_EVERY slots the link INITs the board again (a resume at the slot it is
# at: `_snapshot`), which makes the board take a snapshot of its algorithm's state, so
# that its journal (the fitnesses since the last snapshot) stays short: its flash work per
# slot is bounded, and a run has no length limit (board/journal.py).
SNAPSHOT_EVERY = 32
SNAPSHOT_TIMEOUT = 10.0  # seconds for each answer while the board takes its snapshot
SNAPSHOT_TRIES = 4
SCROLL = 60.0  # seconds to wait for the REPL after the error
QUIET = 0.3  # seconds without a line from the board: its REPL waits at its prompt
BOOT = 30.0  # seconds to wait for the board's HELLO after INSTALL
TYPED, TYPING = 16, 0.02  # INSTALL goes to the REPL 16 bytes at a time, 20 ms apart
# The INIT parameters the board takes, and the core's defaults (the parameter table's) of
# those it does not: it runs them at these.
TAKES = ("n_genes", "seed", "hall_of_fame_size", "restart_after")
_CORE = defaults("restart")  # (1+1)-online's parameters and the restart's
DEFAULTS = {
    **{name: value for name, value in _CORE.items() if name not in TAKES},
    "recovery": RECOVERY.default,
    "controller": CONTROLLER_KEYS[0].default,
}
_STEPS = {k.name: str(k.default) for k in TOP_LEVEL if k.name.endswith("_steps")}
ALGORITHMS = ("online", "restart")  # the board's (INIT says o or r)


def check(payload: bytes) -> str:
    return f"{int.from_bytes(payload, 'little') % PRIME:08x}"


def frame(payload: str) -> bytes:
    """One mb3 line."""
    data = payload.encode("ascii")
    return data + b"*" + check(data).encode("ascii") + b"\n"


def parse(line: bytes) -> list[str] | None:
    """The fields of a mb3 line, or None if it is not one (bad check or framing)."""
    data = line.replace(b"\x00", b"").rstrip(b"\r\n")
    star = data.rfind(b"*")
    if star < 0 or len(data) - star - 1 != 8 or any(b < 0x20 or b > 0x7E for b in data):
        return None
    if data[star + 1 :].decode("ascii") != check(data[:star]):
        return None
    return data[:star].decode("ascii").split(" ")


def fixed(x: float) -> str:
    """A STEP value: 4 hex digits n for (n - 32768) / 16384, clipped to [-2, 2)."""
    n = round(x * 16384.0) + 32768
    return f"{min(max(n, 0), 0xFFFF):04x}"


def single(text: str) -> float | None:
    """An mb3 float (8 hex digits of a single) as a double; "-" is None.

    The micro:bit's floats are singles without their last 2 bits (30 bits: MicroPython
    keeps a float in a tagged word), so the double is the shortest decimal whose single,
    cut to 30 bits, is the board's: the board's 0.01 (0.009999998) is the host's 0.01, and
    the host's checks of the run's ranges hold for a board that computes that way.
    """
    if text == "-":
        return None
    if len(text) != 8:
        raise ValueError(text)
    bits = int(text, 16) & ~3
    value = struct.unpack(">f", bytes.fromhex(text))[0]
    for digits in range(1, 10):
        shortest = float(f"{value:.{digits}g}")
        if struct.unpack(">I", struct.pack(">f", shortest))[0] & ~3 == bits:
            return shortest
    return float(str(np.float32(value)))


def _double(text: str) -> str:
    return P.encode_float(single(text))


class CompactLink(Transport):
    """A transport that speaks mb3 to a micro:bit board (see the module docstring)."""

    def __init__(self, inner: Transport) -> None:
        self.inner = inner
        self.description = inner.description
        self.compact = False
        self.settle = SETTLE
        self.min_free_heap: int | None = None
        self.installs = 0  # how many times the link has typed INSTALL
        self.armed = True  # may a REPL's line make it type INSTALL?
        self.hello = b""  # the host's last HELLO (a REPL echoes it)
        self.hall: list[str] = []  # the HOF lines of an answer to FINISH, until its FINAL
        self.queued: list[bytes] = []  # lines for the host, translated already
        self.snapshot_every = SNAPSHOT_EVERY
        self.snapshots = 0  # how many times the link has had the board take a snapshot
        self._init_fields: list[str] = []  # the run's mb3 INIT line
        self._snapshot_at = 0  # the slot count of the board's last INIT
        self._end = (0, -1)  # (slot count, step) of the last END from the board
        self._step_line = b""  # the last STEP line written, and its step
        self._step = -1

    # -- host to board -----------------------------------------------------------

    def write(self, data: bytes) -> None:
        if not self.compact and data.startswith(b"HELLO"):
            # "\r" too: a board at its REPL runs the line and echoes it (see _install); a
            # board's program reads the line without it
            data = data.rstrip(b"\n") + b"\r\n"
            self.hello = data.rstrip(b"\r\n")
        if self.compact:
            data = self._to_board(data)
            if self.settle:
                # The first mb3 line waits a moment: the board may still hold a HELLO of
                # the host's that came after its boot, and that HELLO and this line
                # together could overflow its UART's 63 bytes.
                time.sleep(self.settle)
                self.settle = 0.0
            if data.startswith(b"STEP "):
                step = int(data.split(b" ")[1])
                slots, end_step = self._end
                if (
                    step == end_step + 1 == self._step + 1
                    and slots - self._snapshot_at >= self.snapshot_every
                ):
                    self._snapshot()
                self._step_line, self._step = data, step
        self.inner.write(data)

    def _snapshot(self) -> None:
        """The board INITed again at the slot and step of its last END (as the host resumes
        a board that has reset: it takes a snapshot of its algorithm's state at INIT), and
        the step of that END sent again, whose OUT it answers as before; then the host's
        next STEP goes on. The host sees nothing of it but the time it takes."""
        slots, step = self._end
        fields = list(self._init_fields)
        fields[5:7] = [str(slots), str(step)]
        self._ask(frame(" ".join(fields)), ["READY", str(slots), str(step)])
        self._ask(self._step_line, ["OUT", str(step)])
        self._snapshot_at = slots
        self.snapshots += 1

    def _ask(self, line: bytes, expected: list[str]) -> None:
        """`line` to the board until it answers a line that starts with `expected`."""
        for _ in range(SNAPSHOT_TRIES):
            self.inner.write(line)
            deadline = time.monotonic() + SNAPSHOT_TIMEOUT
            try:
                while (left := deadline - time.monotonic()) > 0:
                    fields = parse(self.inner.readline(left))
                    if fields and fields[: len(expected)] == expected:
                        if fields[0] == "READY":
                            self._heap(fields[3])
                        return
                    if fields and fields[0] == "ERR":
                        raise P.ProtocolError(
                            f"the micro:bit refused its snapshot at slot {self._end[0]}:"
                            f" {self._to_host(fields)}"
                        )
            except BoardTimeout:
                pass
        raise BoardTimeout(
            f"the micro:bit did not answer {' '.join(expected[:1])} while taking its snapshot"
            f" at slot {self._end[0]} ({SNAPSHOT_TRIES} tries of {SNAPSHOT_TIMEOUT:g} s)"
        )

    def _to_board(self, data: bytes) -> bytes:
        payload = data.rstrip(b"\n")
        payload = payload[: payload.rfind(b"*")].decode("ascii")
        fields = payload.split(" ")
        kind = fields[0]
        if kind == "STEP":
            values = "".join(fixed(P.decode_float(t) or 0.0) for t in fields[2:])
            line = frame(f"STEP {fields[1]} {values}")
        elif kind == "INIT":
            line = frame(self._init(fields))
            self._init_fields = line.decode("ascii").rsplit("*", 1)[0].split(" ")
            self._snapshot_at = int(self._init_fields[5])
        elif kind == "HELLO":
            line = frame("HELLO")  # short: it may wait in the UART beside an INIT
        else:
            line = frame(payload)
        if len(line) > MAX_TO_BOARD:
            raise P.ProtocolError(
                f"a {kind} line of {len(line)} bytes is too long for the micro:bit"
                f" (at most {MAX_TO_BOARD})"
            )
        return line

    def _init(self, fields: list[str]) -> str:
        # INIT 4 <n_in> <n_out> <algorithm> <slots> <step> key=value... ->
        # INIT mb3 <n_in> <n_out> <algorithm> <slots> <step> <seed in hex> <hof> <rec> <eval> <restart_after>
        n_in, n_out, algorithm, slots, step = fields[2:7]
        if algorithm not in ALGORITHMS:
            raise P.ProtocolError(
                f"the micro:bit board runs {' and '.join(ALGORITHMS)}, not {algorithm}"
                " (its heap holds no other algorithm)"
            )
        params: dict[str, str] = {}
        for item in fields[7:]:
            key, _, value = item.partition("=")
            params[key] = value
        for key, value in params.items():
            if key in TAKES or key in ("recovery_steps", "evaluation_steps"):
                continue
            if key not in DEFAULTS or _param(value) != DEFAULTS[key]:
                raise P.ProtocolError(
                    f"the micro:bit board takes no {key}={value} (it runs {key} at its"
                    f" default, {DEFAULTS.get(key)!r}; it takes {', '.join(TAKES)},"
                    " recovery_steps and evaluation_steps)"
                )
        hall = params.get("hall_of_fame_size", "-")
        if not (hall.isdigit() and 1 <= int(hall) <= MAX_HALL):
            raise P.ProtocolError(
                f"the micro:bit board keeps a hall of fame of 1 to {MAX_HALL} entries"
                f" (its heap holds no more), got hall_of_fame_size={hall}"
            )
        if int(params.get("n_genes", (int(n_in) + 1) * int(n_out))) != (int(n_in) + 1) * int(n_out):
            raise P.ProtocolError("n_genes must be (n_in + 1) * n_out for the micro:bit board")
        restart = (
            params.get("restart_after", str(_CORE["restart_after"]))
            if algorithm == "restart"
            else "-"
        )
        seed = int(params.get("seed", str(_CORE["seed"])))  # in hex: 64-bit seeds are long
        return (
            f"INIT {VERSION} {n_in} {n_out} {algorithm[0]} {slots} {step} {seed:x}"
            f" {params.get('hall_of_fame_size', '-')}"
            f" {params.get('recovery_steps', _STEPS['recovery_steps'])}"
            f" {params.get('evaluation_steps', _STEPS['evaluation_steps'])} {restart}"
        )

    def _unless_not_installed(self, line: bytes) -> bytes:
        """`line`, or if it says that the board has not installed its files, the board's
        line after INSTALL has been typed at its REPL (see `_install`): its HELLO, or a
        line of its next boot to look at again. The REPL's echo of the host's HELLO (its
        prompt unseen) is no HELLO of the board's: an empty line."""
        while True:
            text = line.lstrip(b"\x00")
            echo = bool(self.hello) and text.rstrip(b"\r\n") == self.hello
            if MISSING in text:
                self.armed = True  # a boot that found no files (again)
            at_repl = MISSING in text or BANNER in text or text.startswith(PROMPT) or echo
            if not (at_repl and self.armed and self.installs < MAX_INSTALLS):
                return b"\n" if echo else line
            self.armed = False  # the REPL's lines that follow are no new boot's
            said = self._install(wait_for_repl=MISSING in text)
            if said is None:
                return b"\n" if echo else line
            if _says_hello(said):
                return said
            line = said

    def _install(self, *, wait_for_repl: bool) -> bytes | None:
        """Type INSTALL at the REPL of a board without its files (`wait_for_repl`: first
        wait until its REPL starts), once the REPL is quiet (it has answered what came
        while it started, and waits at its prompt), as a person types (`type_at_repl`).
        Returns the board's HELLO after its reset, or its error if it found no files again
        (None if neither came). A board that says HELLO before anything is typed runs its
        program: nothing is typed, and that line is returned."""
        deadline = time.monotonic() + SCROLL
        while wait_for_repl:
            line = self.inner.readline(max(deadline - time.monotonic(), 0.0))
            if _says_hello(line):
                return line
            wait_for_repl = BANNER not in line
        try:
            while True:
                line = self.inner.readline(QUIET)
                if _says_hello(line):
                    return line
        except BoardTimeout:
            pass
        self.inner.write(b"\x03")  # Ctrl-C: the REPL drops any line it holds
        type_at_repl(self.inner, INSTALL)
        self.installs += 1
        # the board copies its files and resets: its HELLO, before the host's wait for it
        # (which the scroll may have outlasted) ends
        deadline = time.monotonic() + BOOT
        with contextlib.suppress(BoardTimeout):
            while (left := deadline - time.monotonic()) > 0:
                line = self.inner.readline(left)
                if _says_hello(line) or MISSING in line:
                    return line
        return None

    # -- board to host -----------------------------------------------------------

    def readline(self, timeout: float) -> bytes:
        if self.queued:
            return self.queued.pop(0)
        while True:
            line = self.inner.readline(timeout)
            if not self.compact and not _says_hello(line):
                line = self._unless_not_installed(line)
            fields = parse(line)
            if not self.compact:
                if fields is None or fields[:2] != ["HELLO", VERSION]:
                    return line
                self.compact = True
            if fields is None:
                if not line.strip(b"\x00\r\n"):
                    continue  # the micro:bit's stray byte at boot
                return _spoiled(line)
            if fields[0] == "END" and len(fields) > 2 and fields[1].isdigit():
                self._end = (int(fields[2]) + 1, int(fields[1]))
            try:
                if fields[0] == "HOF":  # held until FINAL, which says how many came
                    self.hall.append(self._hof(fields))
                    continue
                if fields[0] == "FINAL":
                    n = len(self.hall)
                    self.queued = [P.frame(f"HOF {i} {n} {t}") for i, t in enumerate(self.hall)]
                    self.queued.append(P.frame(self._to_host(fields)))
                    self.hall = []
                    return self.queued.pop(0)
                self.hall = []  # any other line: an answer to FINISH cut short (a reset)
                return P.frame(self._to_host(fields))
            except (ValueError, IndexError, KeyError):
                return _spoiled(line)

    def _hof(self, f: list[str]) -> str:
        """A HOF line's fields after `HOF <i> <n>` (the link numbers them: the board's line
        is HOF <score> <evaluations> <adopted_at> <end> <genes>)."""
        head = [_double(f[1]), f[2], f[3], ENDS[f[4]]]
        return " ".join(head + [_double(t) for t in f[5:]])

    def _heap(self, text: str) -> None:
        free = int(text)
        if free >= 0:
            self.min_free_heap = (
                free if self.min_free_heap is None else min(self.min_free_heap, free)
            )

    def _to_host(self, f: list[str]) -> str:
        kind = f[0]
        if kind == "HELLO":
            self._heap(f[3])
            return f"HELLO {P.PROTOCOL_VERSION} embevo"
        if kind == "READY":
            self._heap(f[3])
            return f"READY {f[1]} {f[2]}"
        if kind == "END":
            self._heap(f[9])
            return " ".join(
                [
                    "END",
                    f[1],
                    f[2],
                    KINDS[f[3]],
                    EVENTS[f[4]],
                    _double(f[5]),
                    _double(f[6]),
                    f[7],
                    _double(f[8]),
                ]
            )
        if kind == "OUT":
            return " ".join(["OUT", f[1], f[2]] + [_double(t) for t in f[3:]])
        if kind == "FINAL":  # FINAL <slots> <n> <champion_fitness> <free> <genes>
            self._heap(f[4])
            return " ".join(["FINAL", f[1], f[2], _double(f[3])] + [_double(t) for t in f[5:]])
        if f[:2] == ["ERR", "i"]:
            return "NORUN"  # a STEP or FINISH reached a board without a run (it reset)
        if len(f) > 1 and (kind, f[1]) in REPLIES:
            return f"{kind} " + REPLIES[kind, f[1]].format(*f[2:3])
        if kind == "ERR" and len(f) > 1 and f[1].startswith("OSError(28"):
            return f"ERR {FLASH_FULL}"
        return " ".join(f)  # CLOSED, an ERR with the board's exception

    def close(self) -> None:
        self.inner.close()


def type_at_repl(transport: Transport, line: str) -> None:
    """`line` and Enter typed at a micro:bit's REPL, `TYPED` bytes every `TYPING` seconds:
    the REPL echoes each character, and the board's UART buffer is small."""
    typed = line.encode("ascii") + b"\r"
    for k in range(0, len(typed), TYPED):
        time.sleep(TYPING)
        transport.write(typed[k : k + TYPED])


def _says_hello(line: bytes) -> bool:
    """Whether `line` is the micro:bit board's HELLO (its program runs)."""
    fields = parse(line)
    return fields is not None and fields[:2] == ["HELLO", VERSION]


def _param(text: str) -> object:
    if text == "-":
        return None
    if text.startswith("f") and len(text) == 17:
        return P.decode_float(text[1:])
    body = text[1:] if text.startswith("-") else text
    return int(text) if body.isdigit() else text


def _spoiled(line: bytes) -> bytes:
    """`line` made sure to fail the host's checksum (a corrupted mb3 line)."""
    data = line.rstrip(b"\r\n")
    star = data.rfind(b"*")
    payload = data[:star] if star >= 0 else data
    good = binascii.crc32(payload) & 0xFFFFFFFF
    if star >= 0 and data[star + 1 :] == f"{good:08x}".encode():
        return payload + b"*" + f"{good ^ 1:08x}".encode() + b"\n"
    return data + b"\n"
