# ruff: noqa: F821
# The algorithm's tell and hall of fame on the micro:bit board (resident, in the board's
# namespace: see base.py and ask.py).


def keep(why):
    # the champion's reign ends (why: r replaced, s restart, n end); it stays in the hall
    # if it is among the best: the higher score first, then the earlier reign
    u = reign
    if not u[1]:
        return
    h = hall
    j = len(h)
    while j > 0 and not (h[j - 1][0] > u[0] or (h[j - 1][0] == u[0] and h[j - 1][2] <= u[2])):
        j -= 1
    if hall_of_fame_size is None or j < hall_of_fame_size:
        # the entry: the last one's when the hall is full, else a free one. The new entry
        # takes the spare genome file (its number is reign[3]), and the last one's file is
        # the spare from now on: it is written over at a later entry at the earliest, so
        # that the journal (a slot ahead of the host at most) never finds the genome of an
        # entry of the slot it resumes at written over (journal.py)
        if len(h) == hall_of_fame_size:
            v = h.pop()
            v[4], u[3] = u[3], v[4]
        elif entries:
            v = entries.pop()
        else:
            v = [0, 0, 0, 0, len(h)]  # (no bound: no entry ever drops)
        v[0] = u[0]
        v[1] = u[1]
        v[2] = u[2]
        v[3] = why
        g = open("hil_h%d" % v[4], "wb")
        g.write(struct.pack("<%dd" % len(champion), *champion))
        g.close()
        h.insert(j, v)
    u[1] = 0


def tell(f):
    # the fitness `f` of the slot asked for last; returns its event
    global pending, slots, champion_fitness, reevaluations, sigma, champion, challenger
    g = pending
    pending = None
    slots += 1
    u = reign
    if kind == "e":
        u[0] = u[0] + f
        u[1] += 1
        champion_fitness = f  # reevaluation "overwrite"
        reevaluations += 1
        if restart_after is None or reevaluations < restart_after:
            return "e"
        keep("s")
        # a uniformly random champion over the old one: gene_min + (gene_max - gene_min) * u
        for g in range(len(champion)):
            champion[g] = -4.0 + 8.0 * rnd()
        champion_fitness = None
        sigma = 1.0  # restart_sigma "init": sigma_init
        reevaluations = 0
        return "s"
    if kind == "c" and not f > champion_fitness:
        sigma = min(2.0 * sigma, 4.0)  # sigma_max
        return "r"
    e = "i"
    if kind == "c":  # the old champion is the challenger now
        keep("r")
        champion, challenger = g, champion
        sigma = 0.01  # sigma_min
        reevaluations = 0
        e = "a"
    champion_fitness = f
    u[0] = f
    u[1] = 1
    u[2] = slots - 1
    return e
