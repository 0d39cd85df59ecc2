# ruff: noqa: F821
# A new algorithm on the micro:bit board (an overlay, run after lists.py in the board's
# namespace: see base.py), as embevo.core.online.RestartOnline(n_genes=..., seed=...,
# hall_of_fame_size=..., restart_after=...) (OnePlusOneOnline for restart_after None) with
# the core's defaults for the rest, and its first champion drawn (in the lists of
# lists.py).
if journaled == 0:  # a new run: no journal
    for g in ("hil_ja", "hil_jb", "hil_sa", "hil_sb"):
        try:
            os.remove(g)
        except OSError:
            pass
p_reevaluate = 0.2
spare = None  # the second deviate of the last polar pair
reign[0] = reign[1] = reign[2] = 0  # no reign
sigma = 1.0  # sigma_init
reevaluations = 0
slots = 0  # slots told
kind = None  # the kind of the slot asked for last
pending = None  # its genome, until tell
# the first champion: uniformly random, gene_min + (gene_max - gene_min) * u
for g in range(len(champion)):
    champion[g] = -4.0 + 8.0 * rnd()
champion_fitness = None
