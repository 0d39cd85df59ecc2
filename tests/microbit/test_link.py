"""The micro:bit protocol's lines (mb3) and their translation to and from the host's."""

import pytest

from embevo.hil import protocol as P
from embevo.hil.host import BoardTimeout, Transport
from embevo.hil.microbit import link as link_module
from embevo.hil.microbit.firmware import INSTALL
from embevo.hil.microbit.link import (
    MAX_INSTALLS,
    MAX_TO_BOARD,
    CompactLink,
    fixed,
    frame,
    parse,
    single,
)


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
    board = Lines([frame("HELLO mb3 embevo 4000"), b"\x00\r\n", frame("OUT 0 0 3f800000 00000000")])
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
    board = Lines([frame("HELLO mb3 embevo 4000"), line[:5] + b"X" + line[6:]])
    link = CompactLink(board)
    link.readline(1.0)
    with pytest.raises(P.CorruptedLine):
        P.parse_line(link.readline(1.0))


def test_a_parameter_the_board_does_not_take_is_refused():
    link = CompactLink(Lines([frame("HELLO mb3 embevo 4000")]))
    link.readline(1.0)
    with pytest.raises(P.ProtocolError, match="takes no sigma_min"):
        link.write(P.frame("INIT 3 8 2 restart 0 0 seed=1 sigma_min=f" + P.encode_float(0.5)))
    link.write(P.frame("INIT 3 8 2 restart 0 0 n_genes=18 seed=42 hall_of_fame_size=4"))
    assert link.inner.sent[-1].startswith(b"INIT mb3 8 2 r 0 0 2a 4 60 60 7*")  # the seed in hex


@pytest.mark.parametrize("hall", ["", " hall_of_fame_size=5"])
def test_a_hall_of_fame_the_board_cannot_hold_is_refused(hall):
    link = CompactLink(Lines([frame("HELLO mb3 embevo 4000")]))
    link.readline(1.0)
    with pytest.raises(P.ProtocolError, match="hall of fame of 1 to 4 entries"):
        link.write(P.frame("INIT 3 8 2 restart 0 0 seed=1" + hall))


def test_firmware_refuses_mpy_for_the_micro_bit(tmp_path, capsys):
    from embevo.cli.main import main

    assert main(["firmware", "--board", "microbit", "--mpy", "--out", str(tmp_path)]) != 0
    assert "imports no .mpy" in capsys.readouterr().err


class Repl(Lines):
    """A fake board at its REPL: hands out the given lines, then times out (a quiet REPL)
    until something is typed, then hands out `after`."""

    def __init__(self, lines, after=()):
        super().__init__(lines)
        self.after = list(after)

    def readline(self, timeout):
        if self.lines:
            return self.lines.pop(0)
        if self.after and INSTALL.encode() in b"".join(self.sent):
            return self.after.pop(0)
        raise BoardTimeout("quiet")


@pytest.fixture
def quick(monkeypatch):
    monkeypatch.setattr(link_module, "TYPING", 0.0)
    monkeypatch.setattr(link_module, "QUIET", 0.0)


BOOT_WITHOUT_FILES = [
    b"\x00Traceback (most recent call last):\r\n",
    b'  File "__main__", line 3, in <module>\r\n',
    b"OSError: file not found\r\n",
    b"MicroPython v1.9.2 on 2017-09-01; micro:bit v1.0.1 with nRF51822\r\n",
    b'Type "help()" for more information.\r\n',
]


def test_a_board_without_its_files_gets_the_install_line_at_its_repl(quick):
    board = Repl(BOOT_WITHOUT_FILES, after=[b"\x00\r\n", frame("HELLO mb3 embevo 3120")])
    link = CompactLink(board)
    lines = []
    while not link.compact:
        lines.append(link.readline(1.0))
    # first Ctrl-C (the REPL drops what it holds), then INSTALL and Enter, in pieces
    assert board.sent[0] == b"\x03"
    assert b"".join(board.sent[1:]) == INSTALL.encode() + b"\r"
    assert max(len(piece) for piece in board.sent[1:]) <= 16
    assert lines[0].startswith(b"\x00Traceback") and P.parse_line(lines[-1]).type == "HELLO"
    assert link.installs == 1


def test_the_repl_lines_after_an_install_do_not_make_a_second_one(quick):
    stale = [b">>> HELLO 3 host*c4c9d\r\n", b">>> " + INSTALL.encode() + b"\r\n"]
    board = Repl(BOOT_WITHOUT_FILES + stale, after=[frame("HELLO mb3 embevo 3120")])
    link = CompactLink(board)
    while not link.compact:
        link.readline(1.0)
    assert link.installs == 1 and board.sent.count(b"\x03") == 1


def test_a_board_that_says_hello_while_the_link_waits_gets_nothing_typed(quick):
    # its program runs: a Ctrl-C would stop it
    board = Repl([b">>> HELLO 3 host*c4c9daca\r\n", frame("HELLO mb3 embevo 3120")])
    link = CompactLink(board)
    assert P.parse_line(link.readline(1.0)).type == "HELLO" and link.compact
    assert board.sent == [] and link.installs == 0


def test_a_board_that_stays_without_files_is_installed_at_most_twice(quick):
    board = Repl(BOOT_WITHOUT_FILES, after=BOOT_WITHOUT_FILES * 3)
    link = CompactLink(board)
    with pytest.raises(BoardTimeout):
        while True:
            link.readline(1.0)
    assert link.installs == MAX_INSTALLS == 2
    assert board.sent.count(b"\x03") == 2


def test_a_hello_to_a_board_not_yet_speaking_mb3_ends_with_a_carriage_return():
    # a board at its REPL runs (and echoes) a line only at a "\r"; the board's program
    # and a generic board strip it
    board = Lines([])
    CompactLink(board).write(P.frame("HELLO 3 host"))
    assert board.sent[0].endswith(b"\r\n") and P.parse_line(board.sent[0]).type == "HELLO"


def test_the_repl_echo_of_the_hosts_hello_is_no_hello_of_the_board(quick):
    # a board that reached its REPL before the host opened the line: its prompt is lost,
    # its echo of the host's HELLO is a valid HELLO line
    hello = P.frame("HELLO 3 host")
    board = Repl([hello.rstrip(b"\n") + b"\r\n"], after=[frame("HELLO mb3 embevo 3120")])
    link = CompactLink(board)
    link.write(hello)
    assert P.parse_line(link.readline(1.0)).fields[1] == "embevo" and link.compact
    assert link.installs == 1


def test_an_echo_of_the_hosts_hello_after_the_installs_is_an_empty_line(quick):
    hello = P.frame("HELLO 3 host")
    link = CompactLink(Lines([hello.rstrip(b"\n") + b"\r\n"]))
    link.installs = MAX_INSTALLS
    link.write(hello)
    assert link.readline(1.0).strip() == b"" and not link.compact


def test_a_board_whose_flash_is_full_says_so_in_words():
    board = Lines([frame("HELLO mb3 embevo 4000"), frame("ERR OSError(28,)")])
    link = CompactLink(board)
    link.readline(1.0)
    said = P.parse_line(link.readline(1.0))
    assert said.type == "ERR" and "flash is full" in " ".join(said.fields)
    assert "flash it again" in " ".join(said.fields)


def test_an_init_with_the_experiments_64_bit_seed_fits_the_micro_bits_uart():
    # the seed in hex: a resume late in a long run of short slots still fits 63 bytes
    link = CompactLink(Lines([frame("HELLO mb3 embevo 4000")]))
    link.readline(1.0)
    seed = 2**64 - 1
    link.settle = 0.0
    fields = f"INIT 4 8 2 restart 20000 40000 n_genes=18 seed={seed} hall_of_fame_size=4"
    link.write(P.frame(fields + " recovery_steps=1 evaluation_steps=1"))
    sent = link.inner.sent[-1]
    assert sent.startswith(b"INIT mb3 8 2 r 20000 40000 ffffffffffffffff 4 1 1 7*")
    assert len(sent) <= 63
