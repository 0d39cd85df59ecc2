"""Seeded fuzz of the protocol on both sides (protocol_fuzz.py): the host's parser and loop
end in a message, a success or a named ProtocolError, and the MicroPython board answers
every fuzzed line with a protocol line, never dies, never hangs. benchmarks/hil_fuzz.py runs
more cases and prints the counts."""

import random
import subprocess
import sys

import pytest
from hil_helpers import BOARD_HEAP_KB, MICROPYTHON, SETTINGS, needs_micropython
from protocol_fuzz import framed, fuzz_board, fuzz_host_loop, fuzz_parser, summary

from embevo.hil import protocol as P
from embevo.hil.firmware import write_bundle


def test_the_host_parser_fuzzed():
    counts = fuzz_parser(random.Random(1), 3000)
    assert counts["tracebacks"] == 0, summary(counts)
    assert counts["parsed"] + counts["clean errors"] == counts["inputs"] == 3000
    assert counts["parsed"] > 0 and counts["clean errors"] > 0  # both outcomes reached


def test_the_host_loop_fuzzed():
    counts = fuzz_host_loop(random.Random(2), 60)
    assert counts["tracebacks"] == 0 and counts["hangs"] == 0, summary(counts)
    assert counts["success"] + counts["clean errors"] == counts["inputs"] == 60
    assert counts["clean error: lie"] > 0 and counts["clean error: corrupted"] > 0, summary(counts)


@needs_micropython
@pytest.mark.parametrize("seed", [3, 4])
def test_the_micropython_board_fuzzed(tmp_path, seed):
    write_bundle(tmp_path, mpy=True)
    argv = [str(MICROPYTHON), "-X", f"heapsize={BOARD_HEAP_KB}k", "main.py"]
    counts = fuzz_board(argv, str(tmp_path), random.Random(seed), 2000)
    assert counts["inputs"] == 2000, summary(counts)
    assert counts["tracebacks"] == counts["board deaths"] == counts["hangs"] == 0, summary(counts)
    # Every kind of answer was reached: refusals, and real runs among the fuzz.
    for kind in ("NAK", "ERR", "READY", "OUT", "END", "FINAL", "CLOSED"):
        assert counts[f"answer {kind}"] > 0, summary(counts)


def board_argv(folder, micropython):
    if micropython:
        write_bundle(folder, mpy=True)
        return [str(MICROPYTHON), "-X", f"heapsize={BOARD_HEAP_KB}k", "main.py"]
    write_bundle(folder)
    return [sys.executable, "main.py"]


@pytest.mark.parametrize(
    "micropython",
    [
        pytest.param(True, marks=needs_micropython, id="micropython"),
        pytest.param(False, id="cpython"),
    ],
)
def test_the_issues_inputs_are_refused_and_the_board_goes_on(tmp_path, micropython):
    # Non-UTF-8 bytes (a UnicodeError in readline() once; checksummed, an ERR), a 5,000-byte
    # line (a MemoryError once) and a 402-byte one, then a real run's first lines.
    argv = board_argv(tmp_path, micropython)
    lines = [b"\xff\xfe\x80 STEP 1\n", framed(b"STEP \xff\xfe 1")]  # the second checksummed
    init = P.frame("INIT " + " ".join(SETTINGS.init_fields(0, 0)))
    step = P.encode("STEP", 0, *[0.5] * 10)
    data = lines[0] + lines[1] + b"x" * 5000 + b"\n" + b"\xc3" * 401 + b"\n" + init + step
    result = subprocess.run(argv, input=data, capture_output=True, cwd=tmp_path, timeout=30)
    answers = [P.parse_line(line) for line in result.stdout.splitlines()]
    assert [m.type for m in answers] == ["HELLO", "NAK", "ERR", "NAK", "NAK", "READY", "OUT"]
    assert [" ".join(m.fields) for m in answers[1:5:2]] == ["corrupted line", "line too long"]
    assert answers[2].fields[0] in ("UnicodeError:", "UnicodeDecodeError:")
    assert answers[4].fields == ("line", "too", "long")
    assert result.returncode == 0
