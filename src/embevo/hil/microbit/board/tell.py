# ruff: noqa: F821
# The algorithm's tell on the micro:bit board (embevo.core.online; an overlay of m.py, run
# in its globals at each slot boundary): the fitness `fitness` of the slot asked for last, and
# its `event`. When a reign ends, hall.py runs next (and fresh.py after it, for a
# restart). Words are letters, on the line too (a word would hold heap):
#   kind of a slot:   i initial, e reevaluation (of the champion), c challenger
#   event of a slot:  i initial, a adopted, r rejected, e reevaluated, s restart
#   end of a reign:   r replaced, s restart, n end (the run finished)
g = pending
pending = None
told = kind  # for the END line (journal.py runs after ask.py)
slots += 1
if kind == "e":
    reign[0] = reign[0] + fitness
    reign[1] += 1
    champion_fitness = reign[0] / reign[1] if average else fitness
    reevaluations += 1
    event = "e"
    if restart_after is not None and reevaluations >= restart_after:
        why = "s"
        ended = reign
        reign = None
        todo[0:0] = ("hall.py", "fresh.py")  # before the rest
        sigma = 1.0  # restart_sigma "init": sigma_init
        reevaluations = 0
        event = "s"
elif kind == "c" and not fitness > champion_fitness:
    sigma = min(2.0 * sigma, 4.0)  # sigma_max
    event = "r"
else:
    event = "i"
    if kind == "c":  # the old champion is the challenger now
        why = "r"
        ended = reign
        todo.insert(0, "hall.py")
        champion, challenger = g, champion
        sigma = 0.01  # sigma_min
        reevaluations = 0
        event = "a"
    champion_fitness = fitness
    reign = reigns[0] if ended is reigns[1] else reigns[1]  # not the one hall.py reads
    reign[0] = fitness
    reign[1] = 1
    reign[2] = slots - 1
g = None
