# ruff: noqa: F821
# The generator seeded as embevo.core.rng.Rng(seed) on the micro:bit board (an overlay,
# run after init.py in the board's namespace: see base.py): every 32-bit word of the seed
# folded into a splitmix32 state, then four splitmix32 outputs are xoshiro128**'s state.


def g(s, MASK=0xFFFFFFFF):
    # (a function: its working values are locals, not the namespace's)
    f = 0  # the splitmix32 state
    j = -1  # the next word of `rng` (-1: folding the seed's words in)
    while j < 4:
        f ^= s & MASK if j < 0 else u
        # one splitmix32 step: a new state, and its output u
        f = f + 0x9E3779B9 & MASK
        u = (f ^ f >> 16) * 0x85EBCA6B & MASK
        u = (u ^ u >> 13) * 0xC2B2AE35 & MASK
        u ^= u >> 16
        if j < 0:
            s >>= 32
            j = 0 if s == 0 else -1
        else:
            rng[j] = u
            j += 1
    if rng[0] == 0 and rng[1] == 0 and rng[2] == 0 and rng[3] == 0:
        rng[0] = 1


g(int(head.split(b" ")[4], 16))  # the seed (hex: a 64-bit seed in 16 digits)
g = None
