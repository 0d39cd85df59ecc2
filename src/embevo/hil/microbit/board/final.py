# ruff: noqa: UP031, F821
# FINISH's lines on the micro:bit board (an overlay, run after finish.py and hall.py in the
# board's namespace: see m.py): the hall of fame and the final champion.
why = None
def hx(x):
    # a float on the line: the 8 hex digits of its single-precision bits, "-" for None
    if x is None:
        return "-"
    return "%08x" % struct.unpack("<I", struct.pack("<f", x))[0]

gc.collect()  # the smallest free heap so far (-1 under CPython)
low = min(low, gc.mem_free()) if hasattr(gc, "mem_free") else -1
# each line made a gene at a time, and the heap collected before each: a line of the
# hall holds 19 floats
for g in hall + [None]:
    gc.collect()
    if g:
        u = "HOF %s %d %d %s" % (hx(g[0]), g[1], g[2], g[3])
    else:
        g = (0, 0, 0, 0, champion)
        u = "FINAL %d %s %d" % (slots, hx(champion_fitness), low)
    for x in g[4]:
        u += " " + hx(x)
    send(u)
g = u = hx = None
running = False
