# ruff: noqa: F821
# INIT on the micro:bit board, after resume.py (an overlay, run in the board's namespace:
# see base.py): the algorithm's state at the log's snapshot, at slot B, from the file that
# snapshot.py wrote, as it wrote it: here its words, then restore_genes.py and
# restore_hall.py (small overlays: the smaller the source, the less heap its compile
# takes) read the rest from `fields` (INIT's line is done with). `opened` is False if
# there is no such snapshot.
try:
    fields = None
    fields = open("hil_sb" if base & 1 else "hil_sa", "rb")
    g = struct.unpack("<8I", fields.read(32))
    rng[0], rng[1], rng[2], rng[3], reevaluations, reign[1], reign[2], reign[3] = g
    todo[0:0] = ["restore_genes.py", "restore_hall.py"]
except Exception:  # (OSError, ValueError; CPython's struct.error): no such snapshot
    if fields:
        fields.close()
    opened.close()
    opened = False
