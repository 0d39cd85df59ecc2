# ruff: noqa: UP031, F821
# A slot's END line on the micro:bit board (an overlay, run after journal.py in
# the board's namespace: see m.py), made last: it stays on the heap until the next step,
# out of the compiler's way.


def hx(x):
    # a float on the line: the 8 hex digits of its single-precision bits, "-" for None
    if x is None:
        return "-"
    return "%08x" % struct.unpack("<I", struct.pack("<f", x))[0]


gc.collect()  # the smallest free heap so far (-1 under CPython)
low = min(low, gc.mem_free()) if hasattr(gc, "mem_free") else -1
cache = "END %d %d %s %s %s %s %d %s %d" % (
    base + steps,
    slots - 1,
    told,
    event,
    hx(fitness),
    hx(sigma),
    reevaluations,
    hx(champion_fitness),
    low,
)
hx = None
