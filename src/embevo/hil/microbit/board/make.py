# ruff: noqa: F821
# A new algorithm on the micro:bit board (an overlay of m.py, run after init.py in its
# globals), as embevo.core.online.RestartOnline(n_genes=..., seed=...,
# hall_of_fame_size=..., restart_after=...) (OnePlusOneOnline for restart_after None)
# with the core's defaults for the rest, and its first champion drawn (fresh.py). The
# defaults that the tests of the board do not vary are constants where they are used
# (gene range -4 to 4 in ask.py and fresh.py; sigma_init 1, sigma_min 0.01, sigma_max 4
# and restart_sigma "init" in tell.py): a global costs the board's heap.
p_reevaluate = 0.2
average = False  # reevaluation "overwrite" (True: "average")
clip = False  # bounds "bounce" (True: "clip")


def mix(x):
    # one splitmix32 step: (new state, output)
    x = (x + 0x9E3779B9) & MASK
    u = ((x ^ (x >> 16)) * 0x85EBCA6B) & MASK
    u = ((u ^ (u >> 13)) * 0xC2B2AE35) & MASK
    return x, u ^ (u >> 16)


# the generator seeded as embevo.core.rng.Rng(seed): every 32-bit word of the seed folded
# in through splitmix32
x = 0
g = seed
while True:
    x, u = mix(x ^ (g & MASK))
    g >>= 32
    if g == 0:
        break
for g in range(4):
    x, u = mix(x ^ u)
    rng[g] = u
if rng[0] == 0 and rng[1] == 0 and rng[2] == 0 and rng[3] == 0:
    rng[0] = 1
mix = x = u = None  # (x and u are long integers: heap)
spare = None
gc.collect()  # the run's lists then go to the heap's lowest holes, out of the compiler's way
champion = [0.0] * ((n_in + 1) * n_out)
challenger = [0.0] * len(champion)
sigma = 1.0  # sigma_init
reevaluations = 0
slots = 0  # slots told
kind = None  # the kind of the slot asked for last
pending = None  # its genome, until tell
ended = None  # a reign that has just ended (hall.py)
reign = None  # the champion's [score, evaluations, adopted_at]: one of `reigns`
hall = []
# the lists of the reigns, made now that the heap is clean (tell.py fills them); the hall's
# entries are made as they come (hall.py), and reused once the hall is full
entries = []
reigns = ([0, 0, 0], [0, 0, 0])
why = None  # how the last reign ended (hall.py)
todo.insert(0, "fresh.py")
