# The algorithm's ask on the micro:bit board (embevo.core.online; compiled at each slot
# boundary, see step.py): the genome of the next slot, the same list until tell.
import math

from step import load

rnd = load("rnd")["rnd"]


def ask(a):
    if a.pending is None:
        s = a.rng
        if a.champion_fitness is None:
            a.kind = "i"
            a.pending = a.champion
        elif rnd(s) < a.p_reevaluate:
            a.kind = "e"
            a.pending = a.champion
        else:
            # the challenger: the champion plus N(0, sigma) on every gene (the polar
            # method, the second deviate of a pair kept in s[4]), kept in the gene range
            a.kind = "c"
            lo = a.gene_min
            hi = a.gene_max
            c = a.champion
            d = a.challenger
            for k in range(len(d)):
                g = s[4]
                if g is None:
                    while True:
                        u = 2.0 * rnd(s) - 1.0
                        v = 2.0 * rnd(s) - 1.0
                        q = u * u + v * v
                        if 0.0 < q < 1.0:
                            break
                    q = math.sqrt(-2.0 * math.log(q) / q)
                    s[4] = v * q
                    g = u * q
                else:
                    s[4] = None
                x = c[k] + (0.0 + a.sigma * g)
                if a.bounds == "bounce":
                    while x < lo or x > hi:
                        x = 2.0 * hi - x if x > hi else 2.0 * lo - x
                else:
                    x = lo if x < lo else (hi if x > hi else x)
                d[k] = x
            a.pending = d
    return a.pending
