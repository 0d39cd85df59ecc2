# ruff: noqa: F821
# INIT on the micro:bit board, after replay.py (an overlay, run in the board's namespace:
# see base.py): a snapshot of the algorithm's state at the slot the run resumes at, in the
# snapshot file that the log does not name (that log stays valid until the next slot's),
# which `base` names once snapshot_hall.py has written the rest: here the generator's 4
# words; reevaluations, the reign's evaluations, start and spare genome file (tell.py), 4
# words; spare, sigma, champion_fitness, the reign's score (NaN for None) and the
# champion's genes, doubles.
try:
    fields = open("hil_sa" if base & 1 else "hil_sb", "wb")
    g = rng[0], rng[1], rng[2], rng[3], reevaluations, reign[1], reign[2], reign[3]
    fields.write(struct.pack("<8I", *g))
    for g in [spare, sigma, champion_fitness, reign[0]] + champion:
        fields.write(struct.pack("<d", float("nan") if g is None else g))
    todo.append("snapshot_hall.py")
except OSError:  # (the flash full): the log goes on from the last snapshot
    pass
g = None
