# ruff: noqa: F821
# The core's random generator on the micro:bit board (an overlay, run before ask.py and
# fresh.py, which drop it: see m.py).


def rnd():
    # the core's generator (embevo.core.rng.Rng): two xoshiro128** outputs make a uniform
    # float in [0, 1), (high * 2**27 + low) / 2**53
    s = rng
    for k in (0, 1):
        x = (s[1] * 5) & MASK
        r = ((((x << 7) | (x >> 25)) & MASK) * 9) & MASK
        t = (s[1] << 9) & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        x = s[3]
        s[3] = ((x << 11) | (x >> 21)) & MASK
        if k == 0:
            h = r >> 6
    return (h * 134217728.0 + (r >> 5)) / 9007199254740992.0
