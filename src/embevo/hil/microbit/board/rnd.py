# The core's random generator (embevo.core.rng.Rng) on the micro:bit board (compiled with
# ask.py, start.py and tell.py's restarts, see step.py), and a fresh random champion, on the state [s0, s1, s2, s3, spare Gaussian].
M = 0xFFFFFFFF


def rnd(s):
    # the core's generator (embevo.core.rng.Rng) on the state [s0, s1, s2, s3, spare]:
    # two xoshiro128** outputs make a uniform float in [0, 1), (high * 2**27 + low) / 2**53
    for k in range(2):
        x = (s[1] * 5) & M
        r = ((((x << 7) | (x >> 25)) & M) * 9) & M
        t = (s[1] << 9) & M
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        x = s[3]
        s[3] = ((x << 11) | (x >> 21)) & M
        if k == 0:
            h = r >> 6
    return (h * 134217728.0 + (r >> 5)) / 9007199254740992.0


def fresh(a):
    # a uniformly random champion, over the old one
    c = a.champion
    for k in range(len(c)):
        c[k] = a.gene_min + (a.gene_max - a.gene_min) * rnd(a.rng)
    a.champion_fitness = None
