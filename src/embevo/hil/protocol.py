"""The hardware-in-the-loop line protocol (docs/hil-protocol.md), host side.

Every line is ``<payload>*<crc32 of payload as 8 lowercase hex digits>\\n``; the payload is
printable ASCII without ``*``, fields separated by single spaces, at most `MAX_LINE` bytes.
Floats travel as the 16 hex digits of their little-endian IEEE 754 double, so both sides
see the same bits (MicroPython's decimal float parser is not correctly rounded); ``-`` is
None. The board side (`board_main.py`) implements the same framing in MicroPython.

`parse_line` is the one entry to anything read from the board: whatever bytes it gets, it
returns a `Message` or raises `CorruptedLine` (a `ProtocolError`, an `EmbevoError`). What a
well-formed line says is then checked for sense (`embevo.hil.checks`): a board that lies is
a `BoardLied`. Any text of the board's that goes into a message passes through `printable`.
"""

from __future__ import annotations

import binascii
import struct
from dataclasses import dataclass

from embevo.errors import EmbevoError

PROTOCOL_VERSION = 4
# A HOF line holds 17 bytes a gene: 64 KB hold 3,800 genes (an MLP 8 -> [32, 32] -> 2 has 1,420).
MAX_LINE = 65536
# The longest line the board reads (it refuses longer ones): host lines are short.
HOST_MAX_LINE = 400

# Board -> host message types, with their field counts (None: variable, checked below).
BOARD_TYPES = (
    "HELLO",
    "READY",
    "END",
    "OUT",
    "NAK",
    "NORUN",
    "ERR",
    "HOF",
    "FINAL",
    "CLOSED",
)
# Host -> board message types.
HOST_TYPES = ("INIT", "STEP", "FINISH", "CLOSE")


class ProtocolError(EmbevoError):
    """Something went wrong on the HIL line; `kind` says what, the message says where."""

    kind = "protocol"


class CorruptedLine(ProtocolError):
    """A line whose checksum, framing or fields are wrong."""

    kind = "corrupted"


class BoardTimeout(ProtocolError):
    """The board did not answer in time (a stalled board, or lines lost every retry)."""

    kind = "timeout"


class BoardReset(ProtocolError):
    """The board said HELLO where an answer was expected: it has restarted."""

    kind = "reset"


class BoardClosed(ProtocolError):
    """The line closed (the board's process exited, the socket or port closed)."""

    kind = "closed"


class BoardError(ProtocolError):
    """The board reported an error of its own (ERR)."""

    kind = "board"


class BoardLied(ProtocolError):
    """A well-formed line that says what an honest board cannot (NaN, out of range, ...)."""

    kind = "lie"


def printable(text: str | bytes, limit: int = 200) -> str:
    """`text` (the board's) safe for a terminal: anything but printable ASCII as an escape."""
    if isinstance(text, (bytes, bytearray)):
        text = bytes(text).decode("latin-1")
    shown = "".join(
        c if " " <= c <= "~" and c != "\\" else c.encode("unicode_escape").decode("ascii")
        for c in text[:limit]
    )
    return shown + ("..." if len(text) > limit else "")


@dataclass(frozen=True)
class Message:
    type: str
    fields: tuple[str, ...]

    def int(self, index: int) -> int:
        return decode_int(self.fields[index])

    def float(self, index: int) -> float | None:
        return decode_float(self.fields[index])


def crc(payload: bytes) -> str:
    return "%08x" % (binascii.crc32(payload) & 0xFFFFFFFF)


def encode_float(x: float | None) -> str:
    if x is None:
        return "-"
    return struct.pack("<d", float(x)).hex()


def decode_float(text: str) -> float | None:
    if text == "-":
        return None
    if len(text) != 16:
        raise CorruptedLine(f"bad float field {text[:20]!r} (expected 16 hex digits)")
    try:
        return struct.unpack("<d", bytes.fromhex(text))[0]
    except ValueError:
        raise CorruptedLine(f"bad float field {text!r} (expected 16 hex digits)") from None


def decode_int(text: str) -> int:
    body = text[1:] if text[:1] == "-" else text
    if not body or len(body) > 18 or not body.isdigit() or not body.isascii():
        raise CorruptedLine(f"bad integer field {text[:20]!r}")
    return int(text)


def frame(payload: str) -> bytes:
    """One line on the wire for `payload`."""
    data = payload.encode("ascii")
    if b"*" in data or b"\n" in data or len(data) + 10 > MAX_LINE:
        raise ValueError(f"payload cannot be framed: {payload[:40]!r}")
    return data + b"*" + crc(data).encode("ascii") + b"\n"


def encode(type_: str, *fields: object) -> bytes:
    parts = [type_]
    for f in fields:
        if f is None:
            parts.append("-")
        elif isinstance(f, float):
            parts.append(encode_float(f))
        else:
            parts.append(str(f))
    return frame(" ".join(parts))


def encode_param(value: object) -> str:
    """An INIT parameter value: int digits, ``-`` (None), ``f`` + hex double, or a bare word."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "f" + encode_float(value)
    text = str(value)
    if not text or not all(c.isalnum() or c in "_." for c in text):
        raise ValueError(f"parameter value {text!r} cannot be sent")
    return text


# Minimum field counts after the type, per board message.
_MIN_FIELDS = {
    "HELLO": 2,
    "READY": 2,
    "END": 8,
    "OUT": 2,
    "NAK": 0,
    "NORUN": 0,
    "ERR": 0,
    "HOF": 7,
    "FINAL": 3,
    "CLOSED": 0,
}


def parse_line(line: bytes | bytearray | str) -> Message:
    """The message in one line read from the board (with or without its line ending).

    Raises CorruptedLine (and nothing else) for anything that is not a well-formed line.
    """
    if isinstance(line, str):
        try:
            line = line.encode("ascii")
        except UnicodeEncodeError:
            raise CorruptedLine("line holds non-ASCII characters") from None
    if not isinstance(line, (bytes, bytearray)):
        raise CorruptedLine(f"expected bytes, got {type(line).__name__}")
    data = bytes(line).rstrip(b"\r\n")
    if not data:
        raise CorruptedLine("empty line")
    if len(data) > MAX_LINE:
        raise CorruptedLine(f"line too long ({len(data)} bytes, at most {MAX_LINE})")
    star = data.rfind(b"*")
    if star < 0 or len(data) - star - 1 != 8:
        raise CorruptedLine(f"no checksum at the end of {_show(data)}")
    payload, check = data[:star], data[star + 1 :]
    if any(b < 0x20 or b > 0x7E for b in payload) or b"*" in payload:
        raise CorruptedLine(f"non-printable bytes in {_show(data)}")
    if check.decode("ascii", "replace") != crc(payload):
        raise CorruptedLine(f"checksum mismatch in {_show(data)}")
    parts = payload.decode("ascii").split(" ")
    type_, fields = parts[0], tuple(parts[1:])
    if type_ not in _MIN_FIELDS:
        raise CorruptedLine(f"unknown message type {type_[:16]!r}")
    if len(fields) < _MIN_FIELDS[type_] or any(not f for f in fields):
        raise CorruptedLine(f"{type_} line with malformed fields: {_show(data)}")
    msg = Message(type_, fields)
    _check_fields(msg)
    return msg


def _check_fields(msg: Message) -> None:
    """Decode every typed field once so that a well-checksummed but bad line is caught here."""
    f = msg.fields
    if msg.type == "HELLO":
        msg.int(0)
    elif msg.type == "READY":
        msg.int(0), msg.int(1)
    elif msg.type == "END":
        msg.int(0), msg.int(1)
        for k in (4, 5, 7):
            msg.float(k)
        msg.int(6)
    elif msg.type == "OUT":
        msg.int(0), msg.int(1)
        if len(f) < 3:
            raise CorruptedLine("OUT line without outputs")
        for k in range(2, len(f)):
            if msg.float(k) is None:
                raise CorruptedLine("OUT line with a missing output")
    elif msg.type == "HOF":  # HOF <i> <n> <score> <evaluations> <adopted_at> <ended_by> <genes>
        index, count = msg.int(0), msg.int(1)
        if not 0 <= index < count:
            raise CorruptedLine(f"HOF line {index} of {count}: no such line")
        msg.int(3), msg.int(4)
        if msg.fields[5] not in ("replaced", "restart", "end"):
            raise CorruptedLine(f"HOF line with an unknown end of reign {msg.fields[5]!r}")
        for k in [2] + list(range(6, len(f))):
            if msg.float(k) is None:
                raise CorruptedLine("HOF line with a missing number")
    elif msg.type == "FINAL":  # FINAL <slots> <HOF lines> <champion_fitness> <genes>
        msg.int(0)
        if msg.int(1) < 0:
            raise CorruptedLine("FINAL line with a negative count of HOF lines")
        for k in range(2, len(f)):
            msg.float(k)


def _show(data: bytes) -> str:
    return "'" + printable(data, 60) + "'"
