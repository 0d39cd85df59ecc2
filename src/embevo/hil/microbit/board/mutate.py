# ruff: noqa: F821
# The challenger on the micro:bit board (embevo.core.online's ask; an overlay, run after
# ask.py in the board's namespace: see m.py).
import math

# the challenger: the champion plus N(0, sigma) on every gene (the polar method,
# the second deviate of a pair kept in `spare`), kept in the gene range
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
    # in the core's default gene range, -4 to 4
    if clip:
        x = -4.0 if x < -4.0 else (4.0 if x > 4.0 else x)
    else:
        while x < -4.0 or x > 4.0:
            x = 8.0 - x if x > 4.0 else -8.0 - x
    challenger[j] = x
pending = challenger
