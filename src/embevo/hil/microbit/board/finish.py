# ruff: noqa: UP031
# FINISH on the micro:bit board (compiled when a FINISH comes, see step.py): the hall of
# fame and the final champion (the journal stays until CLOSE).
from step import hx, load, mem, send


def finish(b):
    a = b.algo
    load("hall")["end"](a, "n")
    for e in a.hall:
        send("HOF %s %d %d %s %s" % (hx(e[0]), e[1], e[2], e[3], " ".join([hx(x) for x in e[4]])))
    mem(b)
    g = " ".join([hx(x) for x in a.champion])
    send("FINAL %d %s %d %s" % (a.slots, hx(a.champion_fitness), b.low, g))
    b.algo = None  # the journal stays until CLOSE: the host may refuse the answer
