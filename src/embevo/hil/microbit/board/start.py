# ruff: noqa: UP031
# INIT on the micro:bit board (compiled when an INIT comes, see step.py), after init.py
# has read the run's settings: make.py makes the algorithm; to resume at slot S, the board replays
# the first S fitnesses of the journal (journal.py) through ask and tell, exact because
# the algorithm is deterministic.
import struct

from step import load, mem, send


def start(b):
    # after init.py: a new run, or one resumed at slot S from the first journal file that
    # holds S slots of this run
    for n in ("hil_ja", "hil_jb"):
        a = load("make")["make"](b)
        load("rnd")["fresh"](a)
        try:
            if b.n:
                h = open(n, "rb")
                if h.read(len(b.head)) != b.head:
                    raise ValueError
                for _ in range(b.n):
                    x = h.read(4)
                    x = struct.unpack("<f", x)[0] if len(x) == 4 else None
                    if x is None or x != x:  # short, or erased flash (NaN)
                        raise ValueError
                    load("ask")["ask"](a)  # compiled for each slot: the heap is small
                    load("tell")["tell"](a, x)
                h.close()
                b.cur = n
            b.algo = a
            return send("READY %d %d %d" % (b.n, b.base, mem(b)))
        except (OSError, ValueError):
            pass
    send("ERR cannot resume at slot %d: no journal of this run holds it" % b.n)
