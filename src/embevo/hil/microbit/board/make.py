# ruff: noqa: F821
# A new algorithm on the micro:bit board (an overlay of m.py, run by init.py in m's
# globals), as embevo.core.online.RestartOnline(n_genes=..., seed=...,
# hall_of_fame_size=..., restart_after=...) (OnePlusOneOnline for restart_after None)
# with the core's defaults for the rest, and its first champion drawn.
n_genes = (n_in + 1) * n_out
gene_min = -4.0
gene_max = 4.0
sigma_init = 1.0
sigma_min = 0.01
sigma_max = 4.0
p_reevaluate = 0.2
average = False  # reevaluation "overwrite" (True: "average")
clip = False  # bounds "bounce" (True: "clip")
restart_at_min = False  # restart_sigma "init" (True: "min")


def mix(x):
    # one splitmix32 step: (new state, output)
    x = (x + 0x9E3779B9) & MASK
    z = ((x ^ (x >> 16)) * 0x85EBCA6B) & MASK
    z = ((z ^ (z >> 13)) * 0xC2B2AE35) & MASK
    return x, z ^ (z >> 16)


# the generator seeded as embevo.core.rng.Rng(seed): every 32-bit word of the seed folded
# in through splitmix32
x = 0
g = seed
while True:
    x, o = mix(x ^ (g & MASK))
    g >>= 32
    if g == 0:
        break
for g in range(4):
    x, o = mix(x ^ o)
    rng[g] = o
if rng[0] == 0 and rng[1] == 0 and rng[2] == 0 and rng[3] == 0:
    rng[0] = 1
del mix
spare = None
champion = [0.0] * n_genes
challenger = [0.0] * n_genes
sigma = sigma_init
reevaluations = 0
slots = 0  # slots told
kind = None  # the kind of the slot asked for last
pending = None  # its genome, until tell
ended = None  # a reign that has just ended (hall.py)
reign = None  # the champion's [score, evaluations, adopted_at]
hall = []
why = None  # how the last reign ended (hall.py)
todo.insert(0, "fresh.py")
