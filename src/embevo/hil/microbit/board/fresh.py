# ruff: noqa: F821
# A uniformly random champion on the micro:bit board, over the old one (an overlay of
# m.py, run by make.py and by tell.py's restarts in its globals).
for g in range(n_genes):
    champion[g] = gene_min + (gene_max - gene_min) * rnd()
champion_fitness = None
