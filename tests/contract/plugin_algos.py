"""User algorithms for the contract's tests: one that keeps the contract, and broken ones,
each breaking one rule that `embevo check` must name."""

import random


class Hill:
    """A hill climber that keeps the contract: re-evaluates every 4th slot, restarts after 3."""

    def __init__(self, *, n_genes, seed, step=0.5):
        self.n_genes = n_genes
        self.rng = random.Random(seed)
        self.step = step
        self.best = [self.rng.uniform(-4, 4) for _ in range(n_genes)]
        self.best_fitness = None
        self.candidate = None
        self.count = 0
        self.again = 0

    def ask(self):
        if self.candidate is None:
            if self.best_fitness is None or self.count % 4 == 3:
                self.candidate = list(self.best)
            else:
                self.candidate = [g + self.rng.gauss(0, self.step) for g in self.best]
        return self.candidate

    def tell(self, fitness):
        self.count += 1
        candidate, self.candidate = self.candidate, None
        if self.best_fitness is None:
            self.best_fitness = fitness
            return "initial"
        if candidate == self.best:
            self.best_fitness = fitness
            self.again += 1
            if self.again >= 3:
                self.again = 0
                self.best = [self.rng.uniform(-4, 4) for _ in range(self.n_genes)]
                self.best_fitness = None
                return "restart"
            return "reevaluated"
        if fitness > self.best_fitness:
            self.best, self.best_fitness, self.again = candidate, fitness, 0
            return "adopted"
        return "rejected"


class Saving(Hill):
    """The same, checkpointing itself."""

    def state_dict(self):
        return {
            "params": {"n_genes": self.n_genes, "step": self.step},
            "rng": repr(self.rng.getstate()),
            "best": self.best,
            "best_fitness": self.best_fitness,
            "candidate": self.candidate,
            "count": self.count,
            "again": self.again,
        }

    @classmethod
    def from_state_dict(cls, state):
        self = cls(seed=0, **state["params"])
        self.rng.setstate(eval(state["rng"]))  # noqa: S307 (the test's own repr)
        for key in ("best", "best_fitness", "candidate", "count", "again"):
            setattr(self, key, state[key])
        return self


class Short(Hill):
    """Asks one gene too few."""

    def ask(self):
        return super().ask()[:-1]


class NaNGene(Hill):
    """Asks a NaN gene from the 10th slot on."""

    def ask(self):
        genome = list(super().ask())
        if self.count >= 10:
            genome[2] = float("nan")
        return genome


class Bounded(Hill):
    """Declares a gene range and leaves it."""

    gene_min = -1.0
    gene_max = 1.0


class Boasting(Hill):
    """Names an event the contract does not have."""

    def tell(self, fitness):
        event = super().tell(fitness)
        return "better" if event == "adopted" else event


class Eager(Hill):
    """Re-evaluates before any champion reigns."""

    def tell(self, fitness):
        event = super().tell(fitness)
        return "reevaluated" if self.count == 1 else event


class Crashing(Hill):
    """tell() raises at the 5th slot."""

    def tell(self, fitness):
        if self.count == 4:
            return {}["missing"]
        return super().tell(fitness)


class Global(Hill):
    """Draws from Python's global generator, not from its seed."""

    def ask(self):
        if self.candidate is None and self.best_fitness is not None:
            self.candidate = [g + random.gauss(0, self.step) for g in self.best]
        return super().ask()


class Forgetful(Saving):
    """Its state_dict() leaves out the generator: a resume goes on differently."""

    def state_dict(self):
        state = super().state_dict()
        state["rng"] = repr(random.Random(0).getstate())
        return state


class NotJson(Saving):
    """Its state_dict() holds a set."""

    def state_dict(self):
        return {**super().state_dict(), "seen": {1, 2}}


class NoTell:
    """No tell()."""

    def __init__(self, *, n_genes, seed):
        self.n_genes = n_genes

    def ask(self):
        return [0.0] * self.n_genes
