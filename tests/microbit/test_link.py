"""The micro:bit protocol's lines (mb2) and their translation to and from the host's."""

import pytest

from embevo.hil import protocol as P
from embevo.hil.host import Transport
from embevo.hil.microbit.link import MAX_TO_BOARD, CompactLink, fixed, frame, parse, single


class Lines(Transport):
    """A fake board: hands out the given lines and keeps what it is sent."""

    def __init__(self, lines):
        self.lines = list(lines)
        self.sent = []

    def write(self, data):
        self.sent.append(data)

    def readline(self, timeout):
        return self.lines.pop(0)


def test_a_line_round_trips_and_a_flipped_byte_is_caught():
    line = frame("OUT 3 1 3f800000 bf000000")
    assert parse(line) == ["OUT", "3", "1", "3f800000", "bf000000"]
    assert parse(line[:4] + bytes([line[4] ^ 1]) + line[5:]) is None
    assert single("3f800000") == 1.0 and single("-") is None


@pytest.mark.parametrize("x", [0.0, 1.0, -1.0, 0.5, 1.99])
def test_step_values_are_fixed_point(x):
    n = int(fixed(x), 16)
    assert abs((n - 32768) / 16384 - x) <= 0.5 / 16384


def test_the_link_translates_a_micro_bit_and_passes_a_generic_board():
    generic = Lines([P.frame("HELLO 2 embevo")])
    link = CompactLink(generic)
    assert P.parse_line(link.readline(1.0)).fields == ("2", "embevo")
    assert not link.compact
    board = Lines([frame("HELLO mb2 embevo 4000"), b"\x00\r\n", frame("OUT 0 0 3f800000 00000000")])
    link = CompactLink(board)
    assert P.parse_line(link.readline(1.0)).type == "HELLO" and link.compact
    out = P.parse_line(link.readline(1.0))  # the stray byte of a boot is skipped
    assert out.float(2) == 1.0 and out.float(3) == 0.0
    assert link.min_free_heap == 4000
    link.write(P.encode("STEP", 0, *([1.0] * 8 + [0.5, 0.0])))
    assert board.sent[-1].startswith(b"STEP 0 " + b"c000" * 8 + b"a0008000*")
    assert len(board.sent[-1]) <= MAX_TO_BOARD


def test_a_corrupted_micro_bit_line_is_a_corrupted_line_for_the_host():
    line = frame("OUT 0 0 3f800000 00000000")
    board = Lines([frame("HELLO mb2 embevo 4000"), line[:5] + b"X" + line[6:]])
    link = CompactLink(board)
    link.readline(1.0)
    with pytest.raises(P.CorruptedLine):
        P.parse_line(link.readline(1.0))


def test_a_parameter_the_board_does_not_take_is_refused():
    link = CompactLink(Lines([frame("HELLO mb2 embevo 4000")]))
    link.readline(1.0)
    with pytest.raises(P.ProtocolError, match="takes no sigma_min"):
        link.write(P.frame("INIT 3 8 2 restart 0 0 seed=1 sigma_min=f" + P.encode_float(0.5)))
    link.write(P.frame("INIT 3 8 2 restart 0 0 n_genes=18 seed=7 hall_of_fame_size=4"))
    assert link.inner.sent[-1].startswith(b"INIT mb2 8 2 r 0 0 7 4 60 60 7*")


@pytest.mark.parametrize("hall", ["", " hall_of_fame_size=9"])
def test_a_hall_of_fame_the_board_cannot_hold_is_refused(hall):
    link = CompactLink(Lines([frame("HELLO mb2 embevo 4000")]))
    link.readline(1.0)
    with pytest.raises(P.ProtocolError, match="hall of fame of 1 to 8 entries"):
        link.write(P.frame("INIT 3 8 2 restart 0 0 seed=1" + hall))


def test_firmware_refuses_mpy_for_the_micro_bit(tmp_path, capsys):
    from embevo.cli.main import main

    assert main(["firmware", "--board", "microbit", "--mpy", "--out", str(tmp_path)]) != 0
    assert "imports no .mpy" in capsys.readouterr().err
