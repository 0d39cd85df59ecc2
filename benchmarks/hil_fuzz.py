"""Fuzz counts of the HIL protocol on both sides (the closing note's numbers).

Run: .venv/bin/python benchmarks/hil_fuzz.py [--parser 40000] [--loop 1000] [--board 20000]

  * the host's parser on --parser fuzzed lines from a board (random bytes, cut and flipped
    real lines, well-checksummed nonsense);
  * the host's loop on --loop fuzzed board sessions (honest answers with fuzz mixed in);
  * the MicroPython unix port board (`embevo firmware --mpy`, the tests' 40 KB heap) on
    --board fuzzed host lines (random and non-UTF-8 bytes, lines of 500 to 6,000 bytes,
    checksummed garbage, real and mutated INIT/STEP/FINISH/CLOSE lines), in batches of 50
    each followed by a HELLO that must be answered within 20 s.

Each prints its inputs, clean outcomes (a message, a success, a named ProtocolError; a NAK
or an ERR from the board) and tracebacks, board deaths and hangs (all expected 0).
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "hil"))

from hil_helpers import BOARD_HEAP_KB, MICROPYTHON  # noqa: E402
from protocol_fuzz import fuzz_board, fuzz_host_loop, fuzz_parser, summary  # noqa: E402

from embevo.hil.firmware import write_bundle  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parser", type=int, default=40000)
    parser.add_argument("--loop", type=int, default=1000)
    parser.add_argument("--board", type=int, default=20000)
    parser.add_argument("--seed", type=int, default=2009)
    args = parser.parse_args()
    t0 = time.perf_counter()
    print("host parser:", summary(fuzz_parser(random.Random(args.seed), args.parser)))
    print("host loop:", summary(fuzz_host_loop(random.Random(args.seed + 1), args.loop)))
    with tempfile.TemporaryDirectory() as folder:
        write_bundle(folder, mpy=True)
        argv = [str(MICROPYTHON), "-X", f"heapsize={BOARD_HEAP_KB}k", "main.py"]
        counts = fuzz_board(argv, folder, random.Random(args.seed + 2), args.board)
        print(f"MicroPython board ({BOARD_HEAP_KB} KB heap):", summary(counts))
    print(f"{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
