"""mEDEA (Bredeche & Montanier, PPSN 2010; docs/algorithms.md, section 7): evolution by spreading genomes.

There is no fitness-based selection: a robot broadcasts its genome to the robots within
radio range; at the end of its lifetime (one slot) it picks one of the genomes it received
during that lifetime uniformly at random, mutates it and runs it. A robot that received
none stays inactive (it does not move nor broadcast) and listens until it receives one.
Genomes that spread are those whose robots meet others: selection by the environment.

The same ask/tell interface as the other algorithms: `ask()` is the genome to run, or
None while inactive; `receive(sender, genome)` is a message from robot `sender`; `tell()`
ends a lifetime (its fitness is only recorded, for the hall of fame and the plots) and
returns "adopted" (a received genome, mutated, is the new one) or "inactive".
"""

from array import array

from embevo.core.online import (
    HallOfFameEntry,
    OnePlusOneOnline,
    check_int,
    check_number,
    insert_entry,
)
from embevo.core.rng import Rng
from embevo.core.variation import fill_uniform, mutate_into, new_genome, set_genome_space

STATE_FORMAT = "embevo.core.medea/1"


class MEDEA:
    """mEDEA. Parameters (all keywords): `n_genes`, `seed`, `gene_min`, `gene_max`, `sigma`
    (the mutation step), `bounds`, `hall_of_fame_size` (each lifetime is an entry)."""

    algorithm_name = "medea"
    param_names = (
        "n_genes",
        "seed",
        "gene_min",
        "gene_max",
        "sigma",
        "bounds",
        "hall_of_fame_size",
    )
    restarts = 0
    reevaluations = 0

    get_params = OnePlusOneOnline.get_params
    take_closed = OnePlusOneOnline.take_closed

    def __init__(
        self,
        *,
        n_genes=18,
        seed=0,
        gene_min=-4.0,
        gene_max=4.0,
        sigma=0.5,
        bounds="bounce",
        hall_of_fame_size=None,
    ):
        set_genome_space(self, n_genes, seed, gene_min, gene_max, bounds, hall_of_fame_size)
        self.sigma = check_number("sigma", sigma, 0.0)
        self._rng = Rng(self.seed)
        self._genome = self._random_genome()
        self._fitness = None
        self._slots = 0
        self._born_at = 0
        self._first = True
        self._active = True
        self._inbox = {}  # sender -> the genome it broadcast this lifetime
        self._hall = []
        self.last_parent = None  # the sender whose genome the last adoption took

    def _random_genome(self):
        return fill_uniform(new_genome(self.n_genes), self._rng, self.gene_min, self.gene_max)

    def _mutate(self, genome):
        return mutate_into(
            new_genome(self.n_genes),
            genome,
            self._rng,
            self.sigma,
            self.gene_min,
            self.gene_max,
            self.bounds == "bounce",
        )

    @property
    def champion(self):
        """The genome running now (the last one, while inactive)."""
        return list(self._genome)

    @property
    def champion_fitness(self):
        """The fitness of the last lifetime (None before the first ends)."""
        return self._fitness

    @property
    def active(self):
        """False while the robot waits, still and silent, for a genome."""
        return self._active

    @property
    def slots(self):
        return self._slots

    @property
    def candidate_kind(self):
        return ("initial" if self._first else "lifetime") if self._active else "inactive"

    @property
    def hall_of_fame(self):
        return list(self._hall)

    def ask(self):
        """The genome to run this lifetime, or None while inactive."""
        return list(self._genome) if self._active else None

    def broadcast(self):
        """What this robot sends to the robots in range (None while inactive)."""
        return self.ask()

    def receive(self, sender, genome):
        """A genome heard from robot `sender` (the latest from each sender counts once)."""
        self._inbox[sender] = array("d", genome)

    def tell(self, fitness=0.0):
        """End the lifetime: record it, then adopt a mutated received genome or go inactive."""
        fitness = check_number("fitness", fitness)
        slot = self._slots
        self._slots += 1
        senders = sorted(self._inbox)  # dicts are unordered on MicroPython: sort for the pick
        if self._active:
            # The lifetime ends "replaced" by a received genome, or "inactive": none came.
            self._fitness = fitness
            ended_by = "replaced" if senders else "inactive"
            entry = HallOfFameEntry(self._genome, fitness, 1, self._born_at, ended_by)
            insert_entry(self._hall, entry, self.hall_of_fame_size)
        self._first = False
        if not senders:
            self._active = False
            self.last_parent = None
            return "inactive"
        parent = senders[int(self._rng.random() * len(senders))]
        self._genome = self._mutate(self._inbox[parent])
        self._inbox = {}
        self._active = True
        self._born_at = slot + 1
        self.last_parent = parent
        return "adopted"

    def finish(self):
        """Nothing stays open: every lifetime was recorded when it ended."""

    def state_dict(self):
        return {
            "format": STATE_FORMAT,
            "algorithm": self.algorithm_name,
            "params": self.get_params(),
            "rng": self._rng.get_state(),
            "genome": list(self._genome),
            "fitness": self._fitness,
            "slots": self._slots,
            "born_at": self._born_at,
            "first": self._first,
            "active": self._active,
            "inbox": [[s, list(self._inbox[s])] for s in sorted(self._inbox)],
            "hall_of_fame": [
                [list(e.genome), e.score, e.evaluations, e.adopted_at, e.ended_by]
                for e in self._hall
            ],
            "last_parent": self.last_parent,
        }

    @classmethod
    def from_state_dict(cls, state):
        from embevo.core.checkpoint import _genome as genome_of
        from embevo.core.checkpoint import _rng_state as check_rng_state

        if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
            raise ValueError("state format is not %r" % STATE_FORMAT)
        try:
            algo = cls(**state["params"])
            n = algo.n_genes
            algo._rng.set_state(check_rng_state(state["rng"]))
            algo._genome = genome_of(state["genome"], n, "state 'genome'")
            algo._fitness = (
                None
                if state["fitness"] is None
                else check_number("state 'fitness'", state["fitness"])
            )
            algo._slots = check_int("state 'slots'", state["slots"], 0)
            algo._born_at = check_int("state 'born_at'", state["born_at"], 0)
            algo._first = state["first"] is True
            algo._active = state["active"] is True
            algo._inbox = {}
            for sender, genome in state["inbox"]:
                algo._inbox[sender] = genome_of(genome, n, "state inbox genome")
            algo._hall = [
                HallOfFameEntry(
                    genome_of(g, n, "state entry genome"),
                    check_number("state entry score", s),
                    e,
                    a,
                    w,
                )
                for g, s, e, a, w in state["hall_of_fame"]
            ]
            algo.last_parent = state["last_parent"]
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError("malformed mEDEA state: %s" % (error,)) from None
        return algo
