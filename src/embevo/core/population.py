"""(mu+1)-online (Haasdijk, Eiben & Karafotias 2010; docs/algorithms.md, section 7), slot by slot.

A population of `mu` genomes lives on board. The first `mu` slots evaluate the random
initial members. Then each slot, with probability `rho`, re-evaluates a member picked by
binary tournament (its fitness becomes the mean of the old and the new), or else runs one
offspring: two binary-tournament parents, averaging crossover, Gaussian mutation; the
offspring replaces the worst member if it is strictly better. The step size follows the
(1+1) rule of this project: sigma_min after a replacement, doubled (up to sigma_max)
after a rejection.

The same interface as OnePlusOneOnline (ask/tell, events "initial", "reevaluated",
"adopted", "rejected"; champion = the best member), the same hall of fame (every genome
that entered the population, scored by the sum of its evaluations while a member), and it
runs on MicroPython like the rest of the core.
"""

from array import array

from embevo.core.online import (
    HallOfFameEntry,
    OnePlusOneOnline,
    check_choice,
    check_int,
    check_number,
    insert_entry,
    next_reign,
)
from embevo.core.rng import Rng
from embevo.core.variation import fill_uniform, mutate_into, new_genome, set_genome_space

STATE_FORMAT = "embevo.core.population/1"


class MuPlusOneOnline:
    """(mu+1)-online. Parameters (all keywords): as OnePlusOneOnline where they share a
    name, plus `mu` (population size, >= 2) and `rho` (re-evaluation probability)."""

    algorithm_name = "mu-plus-one"
    param_names = (
        "n_genes",
        "seed",
        "gene_min",
        "gene_max",
        "mu",
        "rho",
        "sigma_init",
        "sigma_min",
        "sigma_max",
        "bounds",
        "hall_of_fame_size",
    )
    restarts = 0  # never restarts; kept so that every algorithm has the same read-only state
    _proposal = None  # a genome offered by another robot: see `island.propose`

    get_params = OnePlusOneOnline.get_params
    take_closed = OnePlusOneOnline.take_closed

    def __init__(
        self,
        *,
        n_genes=18,
        seed=0,
        gene_min=-4.0,
        gene_max=4.0,
        mu=5,
        rho=0.2,
        sigma_init=1.0,
        sigma_min=0.01,
        sigma_max=4.0,
        bounds="bounce",
        hall_of_fame_size=None,
    ):
        set_genome_space(self, n_genes, seed, gene_min, gene_max, bounds, hall_of_fame_size)
        self.mu = check_int("mu", mu, 2)
        self.rho = check_number("rho", rho, 0.0, 1.0)
        self.sigma_min = check_number("sigma_min", sigma_min, 1e-300)
        self.sigma_max = check_number("sigma_max", sigma_max, self.sigma_min)
        self.sigma_init = check_number("sigma_init", sigma_init, self.sigma_min, self.sigma_max)

        self._rng = Rng(self.seed)
        self._sigma = self.sigma_init
        self._slots = 0
        self._pending_kind = None
        self._pending = None
        self._pending_member = None  # which member a re-evaluation or an initial slot is for
        self._hall = []  # closed entries, best first
        self._members = [self._random_genome() for _ in range(self.mu)]
        self._fitness = [None] * self.mu  # None until a member's first evaluation
        self._entries = [None] * self.mu  # each member's open hall-of-fame entry

    def _random_genome(self):
        return fill_uniform(new_genome(self.n_genes), self._rng, self.gene_min, self.gene_max)

    def _mutate(self, genome):
        return mutate_into(
            new_genome(self.n_genes),
            genome,
            self._rng,
            self._sigma,
            self.gene_min,
            self.gene_max,
            self.bounds == "bounce",
        )

    # -- read-only state ---------------------------------------------------------

    def _best(self):
        best = None
        for i in range(self.mu):
            f = self._fitness[i]
            if f is not None and (best is None or f > self._fitness[best]):
                best = i
        return best

    @property
    def population(self):
        """[(genome as a list, fitness or None)] for every member."""
        return [(list(self._members[i]), self._fitness[i]) for i in range(self.mu)]

    @property
    def champion(self):
        """The best evaluated member (the first member before any evaluation)."""
        best = self._best()
        return list(self._members[0 if best is None else best])

    @property
    def champion_fitness(self):
        best = self._best()
        return None if best is None else self._fitness[best]

    @property
    def reevaluations(self):
        """Re-evaluations of the best member since it entered the population."""
        best = self._best()
        return 0 if best is None else self._entries[best].evaluations - 1

    @property
    def sigma(self):
        return self._sigma

    @property
    def slots(self):
        return self._slots

    @property
    def candidate_kind(self):
        return self._pending_kind

    @property
    def hall_of_fame(self):
        entries = list(self._hall)
        for entry in self._entries:
            if entry is not None:
                insert_entry(entries, entry, self.hall_of_fame_size)
        return entries

    # -- the loop ------------------------------------------------------------------

    def _tournament(self):
        """Binary tournament: the fitter of two members drawn at random (the first on ties)."""
        a = int(self._rng.random() * self.mu)
        b = int(self._rng.random() * self.mu)
        return b if self._fitness[b] > self._fitness[a] else a

    def ask(self):
        if self._pending is None:
            unevaluated = None
            for i in range(self.mu):
                if self._fitness[i] is None:
                    unevaluated = i
                    break
            if unevaluated is not None:
                self._pending_kind = "initial"
                self._pending_member = unevaluated
                self._pending = self._members[unevaluated]
            elif self._rng.random() < self.rho:
                self._pending_kind = "reevaluation"
                self._pending_member = self._tournament()
                self._pending = self._members[self._pending_member]
            elif self._proposal is not None:
                from embevo.core.island import take_proposal

                self._pending_kind = "migrant"  # a genome another robot offered (island model)
                self._pending_member = None
                self._pending = take_proposal(self, new_genome(self.n_genes))
            else:
                self._pending_kind = "challenger"
                self._pending_member = None
                first = self._members[self._tournament()]
                second = self._members[self._tournament()]
                child = array("d", first)
                for k in range(len(child)):  # averaging crossover
                    child[k] = (first[k] + second[k]) / 2.0
                self._pending = self._mutate(child)
        return list(self._pending)

    def tell(self, fitness):
        if self._pending is None:
            raise RuntimeError("tell() called without a pending ask()")
        fitness = check_number("fitness", fitness)
        kind = self._pending_kind
        member = self._pending_member
        candidate = self._pending
        self._pending = None
        self._pending_kind = None
        self._pending_member = None
        slot = self._slots
        self._slots += 1
        # Each member's entry is a reign of its own (`next_reign`).
        if kind == "initial":
            self._fitness[member] = fitness
            self._entries[member] = next_reign(None, "initial", candidate, fitness, slot)[0]
            return "initial"
        if kind == "reevaluation":
            self._fitness[member] = (self._fitness[member] + fitness) / 2.0
            self._entries[member] = next_reign(
                self._entries[member], "reevaluated", None, fitness, slot
            )[0]
            return "reevaluated"
        worst = 0
        for i in range(1, self.mu):
            if self._fitness[i] < self._fitness[worst]:
                worst = i
        # A migrant says nothing about this robot's mutation step: sigma stays.
        if not fitness > self._fitness[worst]:
            if kind == "challenger":
                self._sigma = min(2.0 * self._sigma, self.sigma_max)
            return "rejected"
        self._entries[worst], closed = next_reign(
            self._entries[worst], "adopted", candidate, fitness, slot
        )
        insert_entry(self._hall, closed, self.hall_of_fame_size)
        self._members[worst] = candidate
        self._fitness[worst] = fitness
        if kind == "challenger":
            self._sigma = self.sigma_min
        return "adopted"

    def finish(self):
        """End the run: close every member's hall-of-fame entry with "end"."""
        for i in range(self.mu):
            self._close(i, "end")

    def _close(self, member, reason):
        self._entries[member], closed = next_reign(self._entries[member], reason, None, 0.0, 0)
        if closed is not None:
            insert_entry(self._hall, closed, self.hall_of_fame_size)

    # -- checkpoints -----------------------------------------------------------------

    def state_dict(self):
        def entry(e):
            return (
                None
                if e is None
                else [list(e.genome), e.score, e.evaluations, e.adopted_at, e.ended_by]
            )

        return {
            "format": STATE_FORMAT,
            "algorithm": self.algorithm_name,
            "params": self.get_params(),
            "rng": self._rng.get_state(),
            "sigma": self._sigma,
            "slots": self._slots,
            "pending_kind": self._pending_kind,
            "pending": None if self._pending is None else list(self._pending),
            "pending_member": self._pending_member,
            "proposal": None if self._proposal is None else list(self._proposal),
            "members": [list(g) for g in self._members],
            "fitness": list(self._fitness),
            "entries": [entry(e) for e in self._entries],
            "hall_of_fame": [entry(e) for e in self._hall],
        }

    @classmethod
    def from_state_dict(cls, state):
        from embevo.core.checkpoint import _genome as genome_of
        from embevo.core.checkpoint import _rng_state as check_rng_state

        if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
            raise ValueError(
                "state format %r is not supported (expected %r)"
                % (state.get("format") if isinstance(state, dict) else None, STATE_FORMAT)
            )
        try:
            algo = cls(**state["params"])
            n = algo.n_genes

            def entry(d):
                if d is None:
                    return None
                if not isinstance(d, list) or len(d) != 5:
                    raise ValueError(
                        "state hall-of-fame entry must be [genome, score, evaluations, adopted_at, ended_by]"
                    )
                return HallOfFameEntry(
                    genome_of(d[0], n, "state entry genome"),
                    check_number("state entry score", d[1]),
                    check_int("state entry evaluations", d[2], 1),
                    check_int("state entry adopted_at", d[3], 0),
                    d[4],
                )

            algo._rng.set_state(check_rng_state(state["rng"]))
            algo._sigma = check_number(
                "state 'sigma'", state["sigma"], algo.sigma_min, algo.sigma_max
            )
            algo._slots = check_int("state 'slots'", state["slots"], 0)
            kind = state["pending_kind"]
            if kind is not None:
                check_choice(
                    "state 'pending_kind'",
                    kind,
                    ("initial", "reevaluation", "challenger", "migrant"),
                )
            algo._pending_kind = kind
            algo._pending = (
                None
                if state["pending"] is None
                else genome_of(state["pending"], n, "state 'pending'")
            )
            algo._pending_member = state["pending_member"]
            proposal = state["proposal"]
            algo._proposal = (
                None if proposal is None else genome_of(proposal, n, "state 'proposal'")
            )
            if (
                len(state["members"]) != algo.mu
                or len(state["fitness"]) != algo.mu
                or len(state["entries"]) != algo.mu
            ):
                raise ValueError(
                    "state 'members', 'fitness' and 'entries' must hold mu=%d items" % algo.mu
                )
            algo._members = [genome_of(g, n, "state member genome") for g in state["members"]]
            algo._fitness = [
                None if f is None else check_number("state member fitness", f)
                for f in state["fitness"]
            ]
            algo._entries = [entry(e) for e in state["entries"]]
            algo._hall = [entry(e) for e in state["hall_of_fame"]]
        except (KeyError, TypeError) as error:
            raise ValueError("malformed (mu+1)-online state: %r" % (error,)) from None
        return algo
