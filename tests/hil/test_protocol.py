"""The HIL line protocol: framing round trips, and garbage never raises but ProtocolError."""

import contextlib
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from embevo.errors import EmbevoError
from embevo.hil import protocol as P


def test_frame_and_parse_round_trip():
    line = P.encode("OUT", 12, 3, 0.25, -1.0)
    assert line.endswith(b"\n") and b"*" in line
    msg = P.parse_line(line)
    assert msg.type == "OUT" and msg.int(0) == 12 and msg.int(1) == 3
    assert [msg.float(2), msg.float(3)] == [0.25, -1.0]


@given(st.floats(allow_nan=False))
def test_floats_travel_bit_for_bit(x):
    text = P.encode_float(x)
    assert len(text) == 16
    assert struct.pack("<d", P.decode_float(text)) == struct.pack("<d", x)


def test_errors_say_which_fault_and_are_embevo_errors():
    assert issubclass(P.ProtocolError, EmbevoError)
    good = P.encode("HELLO", 1, "embevo")
    bad = good.replace(b"HELLO", b"HELLP")
    with pytest.raises(P.CorruptedLine, match="checksum"):
        P.parse_line(bad)
    with pytest.raises(P.CorruptedLine, match="no checksum"):
        P.parse_line(b"HELLO 1 embevo\n")
    with pytest.raises(P.CorruptedLine, match="unknown message"):
        P.parse_line(P.frame("WHAT 1"))
    with pytest.raises(P.CorruptedLine, match="malformed"):
        P.parse_line(P.frame("OUT 1"))
    with pytest.raises(P.CorruptedLine, match="float"):
        P.parse_line(P.frame("OUT 1 0 12345"))
    kinds = {P.CorruptedLine.kind, P.BoardTimeout.kind, P.BoardReset.kind, P.BoardClosed.kind}
    assert kinds == {"corrupted", "timeout", "reset", "closed"}


VALID = [
    P.encode("HELLO", 1, "embevo"),
    P.encode("READY", 3, 40, 0.5, -0.5),
    P.encode("END", 39, 2, "challenger", "rejected", 1.5, 2.0, 0, 3.25),
    P.encode("OUT", 40, 3, 0.1, 0.2),
    P.encode("HOF", 0, 1, 12.5, 4, 17, "restart", *[0.1 * k for k in range(18)]),
    P.encode("FINAL", 100, 1, 2.5, *[0.1 * k for k in range(18)]),
    P.encode("NORUN"),
    P.encode("NAK", "corrupted", "line"),
    P.encode("ERR", "MemoryError:"),
]


def parse_or_protocol_error(data):
    """The parsed message, or None where the line was refused with a ProtocolError: any
    other exception escapes and fails the test."""
    with contextlib.suppress(P.ProtocolError):  # the only error allowed
        return P.parse_line(data)
    return None


@settings(max_examples=400, deadline=None)
@given(st.binary(max_size=1200))
def test_random_bytes_never_raise_anything_but_protocol_error(data):
    message = parse_or_protocol_error(data)
    assert message is None or message.type in P.BOARD_TYPES + P.HOST_TYPES


@settings(max_examples=400, deadline=None)
@given(st.sampled_from(VALID), st.data())
def test_truncated_and_flipped_lines_never_raise_anything_but_protocol_error(line, data):
    cut = data.draw(st.integers(0, len(line)))
    parse_or_protocol_error(line[:cut])
    pos = data.draw(st.integers(0, len(line) - 1))
    byte = data.draw(st.integers(0, 255))
    flipped = line[:pos] + bytes([byte]) + line[pos + 1 :]
    parse_or_protocol_error(flipped)
    if flipped != line and flipped.rstrip(b"\r\n") != line.rstrip(b"\r\n"):
        # one changed byte is always caught by the CRC or the framing
        with pytest.raises(P.ProtocolError):
            P.parse_line(flipped)


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=300))
def test_well_checksummed_garbage_never_raises_anything_but_protocol_error(text):
    # a line whose checksum is right but whose fields are nonsense
    payload = text.encode("utf-8", "replace")
    parse_or_protocol_error(payload + b"*" + P.crc(payload).encode() + b"\n")
    for type_ in ("OUT", "END", "READY", "FINAL", "HELLO"):
        p = (type_ + " " + text).encode("utf-8", "replace")
        parse_or_protocol_error(p + b"*" + P.crc(p).encode() + b"\n")


@pytest.mark.parametrize("line", VALID)
def test_valid_lines_parse_also_as_str_and_with_crlf(line):
    assert P.parse_line(line).type == P.parse_line(line.decode().replace("\n", "\r\n")).type


class GarbageBoard:
    """A transport whose board says HELLO, then whatever bytes it is given, then nothing."""

    description = "garbage board"

    def __init__(self, lines):
        self.lines = [P.encode("HELLO", 1, "embevo")] + list(lines)

    def write(self, data):
        pass

    def readline(self, timeout):
        if not self.lines:
            raise P.BoardTimeout("no line from the garbage board")
        return self.lines.pop(0)

    def close(self):
        pass


@settings(max_examples=40, deadline=None)
@given(st.lists(st.one_of(st.binary(max_size=80), st.sampled_from(VALID)), max_size=12))
def test_the_host_loop_fed_garbage_raises_only_protocol_errors(lines):
    from embevo.hil.host import HilHost, HilSettings

    host = HilHost(
        GarbageBoard(lines),
        HilSettings(slots=2, recovery_steps=1, evaluation_steps=1),
        timeout=0.01,
        retries=2,
        hello_timeout=0.05,
        warn=lambda message: None,
    )
    with pytest.raises(P.ProtocolError):
        host.run()
