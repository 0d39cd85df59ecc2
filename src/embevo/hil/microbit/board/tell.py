# The algorithm's tell on the micro:bit board (embevo.core.online; compiled at each slot
# boundary, see step.py; hall.py and rnd.py only when a reign ends). Words are letters, on the line too (a word would hold heap):
#   kind of a slot:   i initial, e reevaluation (of the champion), c challenger
#   event of a slot:  i initial, a adopted, r rejected, e reevaluated, s restart
#   end of a reign:   r replaced, s restart, n end (the run finished)
# A hall-of-fame entry is [score, evaluations, adopted_at, ended_by, genome], best first;
# the reign is [score, evaluations, adopted_at] of the champion.
from step import load


def tell(a, f):
    # the fitness of the slot asked for; returns its event
    kind = a.kind
    g = a.pending
    a.pending = None
    slot = a.slots
    a.slots += 1
    if kind == "e":
        r = a.reign
        r[0] = r[0] + f
        r[1] += 1
        if a.reevaluation == "overwrite":
            a.champion_fitness = f
        else:
            a.champion_fitness = r[0] / r[1]
        a.reevaluations += 1
        if a.restart_after is not None and a.reevaluations >= a.restart_after:
            load("hall")["end"](a, "s")
            load("rnd")["fresh"](a)
            if a.restart_sigma == "init":
                a.sigma = a.sigma_init
            else:
                a.sigma = a.sigma_min
            a.reevaluations = 0
            return "s"
        return "e"
    if kind == "c":
        if not f > a.champion_fitness:
            a.sigma = min(2.0 * a.sigma, a.sigma_max)
            return "r"
        load("hall")["end"](a, "r")
        a.champion, a.challenger = g, a.champion
        a.sigma = a.sigma_min
        a.reevaluations = 0
    a.champion_fitness = f
    a.reign = [f, 1, slot]
    if kind == "i":
        return "i"
    return "a"
