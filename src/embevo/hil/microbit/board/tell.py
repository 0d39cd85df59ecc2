# ruff: noqa: F821
# The algorithm's tell on the micro:bit board (embevo.core.online; an overlay of m.py, run
# in its globals at each slot boundary): the fitness `fit` of the slot asked for last, and
# its `event`. When a reign ends, hall.py runs next (and fresh.py after it, for a
# restart). Words are letters, on the line too (a word would hold heap):
#   kind of a slot:   i initial, e reevaluation (of the champion), c challenger
#   event of a slot:  i initial, a adopted, r rejected, e reevaluated, s restart
#   end of a reign:   r replaced, s restart, n end (the run finished)
g = pending
pending = None
slots += 1
if kind == "e":
    reign[0] = reign[0] + fit
    reign[1] += 1
    champion_fitness = reign[0] / reign[1] if average else fit
    reevaluations += 1
    event = "e"
    if restart_after is not None and reevaluations >= restart_after:
        why = "s"
        ended = reign
        reign = None
        todo[0:0] = ("hall.py", "fresh.py")  # before the rest
        sigma = sigma_min if restart_at_min else sigma_init
        reevaluations = 0
        event = "s"
elif kind == "c" and not fit > champion_fitness:
    sigma = min(2.0 * sigma, sigma_max)
    event = "r"
else:
    event = "i"
    if kind == "c":  # the old champion is the challenger now
        why = "r"
        ended = reign
        todo.insert(0, "hall.py")
        champion, challenger = g, champion
        sigma = sigma_min
        reevaluations = 0
        event = "a"
    champion_fitness = fit
    reign = [fit, 1, slots - 1]
g = None
