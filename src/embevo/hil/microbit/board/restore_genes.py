# ruff: noqa: F821
# INIT on the micro:bit board, after restore.py (an overlay, run in the board's namespace:
# see base.py): the snapshot's doubles (spare, sigma, champion_fitness, the reign's score,
# NaN for None, and the champion's genes).


def g(f):
    # (a function: its working values are locals, not the namespace's)
    global spare, sigma, champion_fitness, slots
    x = struct.unpack("<%dd" % (4 + len(champion)), f.read(32 + 8 * len(champion)))
    # (NaN is None: NaN < 1e30 is false, while the board's NaN equals itself)
    spare, sigma, champion_fitness, reign[0] = (y if y < 1e30 else None for y in x[:4])
    for j in range(len(champion)):
        champion[j] = x[4 + j]
    slots = base >> 1


try:
    g(fields)
except Exception:  # (ValueError; CPython's struct.error): a short snapshot
    opened.close()
    opened = False
g = None
