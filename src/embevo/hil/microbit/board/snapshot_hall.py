# ruff: noqa: F821
# INIT on the micro:bit board, after snapshot.py (an overlay, run in the board's namespace:
# see base.py): the snapshot's hall of fame, each entry's score, evaluations, start, end
# and genome file (the genomes stay in their files); then `base` names the snapshot.
try:
    for g in hall:
        fields.write(struct.pack("<dIIBB", g[0], g[1], g[2], ord(g[3]), g[4]))
    fields.close()
    base = journaled << 1 | (base & 1) ^ 1
except OSError:  # (the flash full): the log goes on from the last snapshot
    pass
fields = g = None
