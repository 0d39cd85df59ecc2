# The journal on the micro:bit board (compiled at each slot boundary, see step.py). After
# every slot, before that slot's END, the board writes the run's INIT fields (but the slot
# count and step) and the fitness of every slot so far, 4 bytes each (single precision,
# little-endian), to one of two files in turn: the micro:bit has no rename and no append,
# so the file it did not write last is always complete. init.py replays it.
import struct

from step import mem

J = ("hil_ja", "hil_jb")


def journal(b, x):
    # the journal under its other name: its first b.n slots, then x
    n = J[0] if b.cur == J[1] else J[1]
    g = open(n, "wb")
    g.write(b.head)
    if b.n:
        h = open(b.cur, "rb")
        h.read(len(b.head))
        k = 4 * b.n
        while k > 0:
            t = h.read(min(k, 64))
            if not t:
                break
            g.write(t)
            k -= len(t)
        mem(b)
        h.close()
    g.write(struct.pack("<f", x))
    g.close()
    b.cur = n
    b.n += 1


def wipe():
    import os

    for n in J:
        try:
            os.remove(n)
        except OSError:
            pass
