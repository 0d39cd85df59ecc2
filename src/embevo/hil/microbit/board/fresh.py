# ruff: noqa: F821
# A uniformly random champion on the micro:bit board, over the old one (an overlay of
# m.py, run after make.py and tell.py's restarts in its globals): gene_min + (gene_max -
# gene_min) * uniform, the core's default range -4 to 4.
for g in range(len(champion)):
    champion[g] = -4.0 + 8.0 * rnd()
champion_fitness = None
