# ruff: noqa: F821
# INIT on the micro:bit board, after restore_genes.py (an overlay, run in the board's
# namespace: see base.py): the snapshot's hall of fame, in the lists of lists.py: for each
# entry, the free list of its genome file while the hall has never been full, else any
# (all are in the hall then).


def g(f):
    # (a function: its working values are locals, not the namespace's)
    e = f.read()
    if len(e) % 18:
        raise ValueError
    for j in range(0, len(e), 18):
        x = struct.unpack("<dIIBB", e[j : j + 18])
        v = ([u for u in entries if u[4] == x[4]] or entries)[0]
        entries.remove(v)
        v[0], v[1], v[2], v[3], v[4] = x[0], x[1], x[2], chr(x[3]), x[4]
        hall.append(v)


if opened:
    try:
        g(fields)
    except Exception:  # (ValueError, IndexError; CPython's struct.error): a damaged one
        opened.close()
        opened = False
fields.close()
fields = g = None
