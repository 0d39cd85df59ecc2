"""Seeded fuzz of the protocol on both sides (protocol_fuzz.py): the host's parser and loop
end in a message, a success or a named ProtocolError, and the MicroPython board answers
every fuzzed line with a protocol line, never dies, never hangs. benchmarks/hil_fuzz.py runs
more cases and prints the counts."""

import random

import pytest
from hil_helpers import BOARD_HEAP_KB, MICROPYTHON, needs_micropython
from protocol_fuzz import fuzz_board, fuzz_host_loop, fuzz_parser, summary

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
