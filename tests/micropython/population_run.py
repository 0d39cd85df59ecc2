# (mu+1)-online, mEDEA and the island model on a synthetic task, unchanged on CPython and
# MicroPython; prints events and genomes as the bytes of their floats, to compare bit for bit.
import struct

from embevo.core.island import propose
from embevo.core.medea import MEDEA
from embevo.core.online import RestartOnline
from embevo.core.population import MuPlusOneOnline


def hexfloat(x):
    return "".join(["%02x" % b for b in struct.pack("<d", x)])  # noqa: UP031 (MicroPython-safe)


def fitness(genome):
    # a smooth task with its optimum at 0.5 on every gene
    total = 0.0
    for g in genome:
        total -= (g - 0.5) * (g - 0.5)
    return total


mu = MuPlusOneOnline(n_genes=8, seed=7, hall_of_fame_size=6)
for _ in range(300):
    event = mu.tell(fitness(mu.ask()))
    print("mu", mu.candidate_kind, event, hexfloat(mu.sigma))
mu.finish()
print("mu champion", " ".join([hexfloat(g) for g in mu.champion]))
for entry in mu.hall_of_fame:
    print("mu hall", hexfloat(entry.score), entry.evaluations, entry.adopted_at, entry.ended_by)

robots = [MEDEA(n_genes=8, seed=s, hall_of_fame_size=4) for s in range(3)]
for slot in range(60):
    genomes = [r.broadcast() for r in robots]
    for j in range(3):
        for i in range(3):
            # robot i reaches robot j on some slots only: a changing radio graph
            if i != j and genomes[i] is not None and (slot + i + 2 * j) % 3 != 0:
                robots[j].receive(i, genomes[i])
    for r in robots:
        genome = r.ask()
        print("medea", r.tell(0.0 if genome is None else fitness(genome)), r.last_parent)
for r in robots:
    print("medea champion", " ".join([hexfloat(g) for g in r.champion]))

islands = [RestartOnline(n_genes=8, seed=10 + s, hall_of_fame_size=4) for s in range(2)]
for slot in range(100):
    for a in islands:
        a.tell(fitness(a.ask()))
    if slot % 10 == 9:
        propose(islands[0], islands[1].champion)
        propose(islands[1], islands[0].champion)
for a in islands:
    print(
        "island champion", hexfloat(a.champion_fitness), " ".join([hexfloat(g) for g in a.champion])
    )
