# ruff: noqa: F821
# The algorithm on the micro:bit board (resident, in the board's namespace: see base.py), as
# embevo.core.online's OnePlusOneOnline and RestartOnline with the core's defaults where
# the board takes none (gene range -4 to 4, sigma_init 1, sigma_min 0.01, sigma_max 4,
# reevaluation "overwrite", bounds "bounce", restart_sigma "init": constants where they
# are used; a global costs the board's heap; p_reevaluate is make.py's).
# make.py makes its state at INIT. Words are letters (a word would hold heap):
#   kind of a slot:   i initial, e reevaluation (of the champion), c challenger
#   event of a slot:  i initial, a adopted, r rejected, e reevaluated, s restart
#   end of a reign:   r replaced, s restart, n end (the run finished)
# The reign of the champion is `reign`, [score, evaluations, adopted_at] (evaluations 0:
# no reign); the hall of fame `hall` holds entries [score, evaluations, adopted_at,
# ended_by, n], best first, made at INIT (`entries`, the free ones) and reused. An
# entry's genome is in the flash, in the file hil_h<n> (doubles, little-endian): the heap
# holds no genome but the champion's and the challenger's.


def ask():
    # `pending`, the genome of the next slot (the same until tell), and its `kind`
    global kind, pending, spare
    if pending is not None:
        return
    if champion_fitness is None:
        kind = "i"
        pending = champion
        return
    if rnd() < p_reevaluate:
        kind = "e"
        pending = champion
        return
    kind = "c"
    # the challenger: the champion plus N(0, sigma) on every gene (the polar method, the
    # second deviate of a pair kept in `spare`), kept in the gene range
    for j in range(len(challenger)):
        g = spare
        if g is None:
            while True:
                u = 2.0 * rnd() - 1.0
                v = 2.0 * rnd() - 1.0
                x = u * u + v * v
                if 0.0 < x < 1.0:
                    break
            x = math.sqrt(-2.0 * math.log(x) / x)
            spare = v * x
            g = u * x
        else:
            spare = None
        x = champion[j] + (0.0 + sigma * g)
        while x < -4.0 or x > 4.0:  # bounds "bounce"
            x = 8.0 - x if x > 4.0 else -8.0 - x
        challenger[j] = x
    pending = challenger
