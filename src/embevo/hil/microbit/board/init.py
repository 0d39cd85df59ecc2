# INIT's fields into the micro:bit board's state (compiled when an INIT comes, see
# start.py).
import os


def init(b, f):
    # INIT mb1 <n_in> <n_out> <algorithm> <slots> <step> <seed> <hof> <rec> <eval> <restart_after>
    if len(f) != 12 or f[1] != b"mb1":
        return "ERR protocol version mismatch: this board speaks mb1"
    b.ni = int(f[2])
    b.r = [0.0] * b.ni
    b.o = [0.0] * int(f[3])
    b.n = int(f[5])
    b.base = int(f[6])  # the step number of the adapter's first step
    b.seed = int(f[7])
    b.hof = None if f[8] == b"-" else int(f[8])
    b.rec = int(f[9])
    b.ev = int(f[10])
    b.ra = None if f[4] == b"online" else int(f[11])
    b.head = b" ".join(f[1:5] + f[7:]) + b"\n"
    b.steps = 0
    b.t = -1  # steps commanded in the current slot (-1: no slot yet)
    b.fit = 0.0
    b.scoring = False
    b.cur = "hil_jb"
    if b.n == 0:  # a new run: no journal
        for n in ("hil_ja", "hil_jb"):
            try:
                os.remove(n)
            except OSError:
                pass
