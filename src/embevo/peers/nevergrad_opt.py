"""Any nevergrad optimizer by name, run online: one candidate per slot, `budget` = the run's slots.

The genome is a bounded `nevergrad.p.Array` (the gene range), starting uniform in it like
(1+1)'s first champion; the parametrization's random state is seeded from the run's seed,
so a run depends on its seed alone. Fitness is told negated (nevergrad minimises).
"""

from __future__ import annotations

import warnings

import numpy as np

from embevo.peers import GENE_MAX, GENE_MIN, BestSoFar, require

TYPE = "nevergrad"
# NGOpt picks scipy's COBYLA for some budgets, which warns about its own settings at every
# start, from nevergrad's worker thread: noise on a run's terminal.
warnings.filterwarnings("ignore", message="COBYLA: Invalid", category=UserWarning)


class Nevergrad:
    """`optimizer`: a name of `nevergrad.optimizers.registry` (OnePlusOne, TBPSA, NGOpt, ...)."""

    def __init__(
        self,
        *,
        n_genes: int,
        seed: int,
        budget: int,
        optimizer: str = "NGOpt",
        gene_min: float = GENE_MIN,
        gene_max: float = GENE_MAX,
    ) -> None:
        ng = require("nevergrad", TYPE)
        registry = ng.optimizers.registry
        if optimizer not in registry:
            close = [
                n for n in sorted(registry) if n.lower().startswith(str(optimizer)[:3].lower())
            ]
            raise ValueError(
                f"optimizer {optimizer!r} is not a nevergrad optimizer"
                + (f" (similar: {', '.join(close[:8])})" if close else "")
            )
        if not gene_max > gene_min:
            raise ValueError(f"gene_max must be > gene_min, got {gene_max!r} <= {gene_min!r}")
        rng = np.random.default_rng(seed)
        x0 = rng.uniform(gene_min, gene_max, n_genes)
        parametrization = ng.p.Array(init=x0, lower=gene_min, upper=gene_max)
        parametrization.random_state = np.random.RandomState(int(rng.integers(2**32)))
        self.optimizer_name = optimizer
        self.optimizer = registry[optimizer](
            parametrization=parametrization, budget=budget, num_workers=1
        )
        self.events = BestSoFar()
        self._pending = None

    def ask(self) -> list[float]:
        if self._pending is None:
            self._pending = self.optimizer.ask()
        return np.asarray(self._pending.value, dtype=np.float64).tolist()

    def tell(self, fitness: float) -> str:
        self.optimizer.tell(self._pending, -float(fitness))
        self._pending = None
        return self.events.event(float(fitness))
