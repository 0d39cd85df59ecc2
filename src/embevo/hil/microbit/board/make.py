# A new algorithm state on the micro:bit board (compiled at INIT, see step.py and
# init.py), seeded as the core's generator (start.py then draws its first champion).
from step import State

M = 0xFFFFFFFF


def mix(x):
    # one splitmix32 step: (new state, output)
    x = (x + 0x9E3779B9) & M
    z = ((x ^ (x >> 16)) * 0x85EBCA6B) & M
    z = ((z ^ (z >> 13)) * 0xC2B2AE35) & M
    return x, z ^ (z >> 16)


def make(b, params=None):
    # a new algorithm state for the run of INIT (init.py), as
    # embevo.core.online.RestartOnline(n_genes=..., seed=..., hall_of_fame_size=...,
    # restart_after=...) (OnePlusOneOnline for restart_after None)
    n_genes = (b.ni + 1) * len(b.o)
    seed = b.seed
    a = State()
    # the parameters INIT does not set: the core's defaults, or `params` (the tests')
    a.gene_min = -4.0
    a.gene_max = 4.0
    a.sigma_init = 1.0
    a.sigma_min = 0.01
    a.sigma_max = 4.0
    a.p_reevaluate = 0.2
    a.reevaluation = "overwrite"
    a.bounds = "bounce"
    a.restart_sigma = "init"
    if params:
        for k in params:
            setattr(a, k, params[k])
    a.hall_of_fame_size = b.hof
    a.restart_after = b.ra
    # the generator's state, seeded as embevo.core.rng.Rng(seed): every 32-bit word of
    # the seed folded in through splitmix32
    m = 0
    while True:
        m, o = mix(m ^ (seed & M))
        seed >>= 32
        if seed == 0:
            break
    s = [0, 0, 0, 0, None]
    for k in range(4):
        m, o = mix(m ^ o)
        s[k] = o
    if s[0] == 0 and s[1] == 0 and s[2] == 0 and s[3] == 0:
        s[0] = 1
    a.rng = s
    a.champion = [0.0] * n_genes
    a.challenger = [0.0] * n_genes
    a.sigma = a.sigma_init
    a.champion_fitness = None
    a.reevaluations = 0
    a.slots = 0
    a.kind = None  # the kind of the slot asked for last
    a.pending = None  # its genome, until tell
    a.reign = None
    a.hall = []
    return a
