# ruff: noqa: F821
# The algorithm's ask on the micro:bit board (embevo.core.online; an overlay of m.py, run
# in its globals at each slot boundary): `pending`, the genome of the next slot (the same
# until tell), and its `kind` (a letter: i initial, e reevaluation, c challenger).
import math

if pending is None:
    if champion_fitness is None:
        kind = "i"
        pending = champion
    elif rnd() < p_reevaluate:
        kind = "e"
        pending = champion
    else:
        # the challenger: the champion plus N(0, sigma) on every gene (the polar method,
        # the second deviate of a pair kept in `spare`), kept in the gene range
        kind = "c"
        for j in range(len(challenger)):
            g = spare
            if g is None:
                while True:
                    u = 2.0 * rnd() - 1.0
                    v = 2.0 * rnd() - 1.0
                    q = u * u + v * v
                    if 0.0 < q < 1.0:
                        break
                q = math.sqrt(-2.0 * math.log(q) / q)
                spare = v * q
                g = u * q
            else:
                spare = None
            x = champion[j] + (0.0 + sigma * g)
            if clip:
                x = gene_min if x < gene_min else (gene_max if x > gene_max else x)
            else:
                while x < gene_min or x > gene_max:
                    x = 2.0 * gene_max - x if x > gene_max else 2.0 * gene_min - x
            challenger[j] = x
        pending = challenger
