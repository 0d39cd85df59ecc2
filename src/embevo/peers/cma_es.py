"""CMA-ES (pycma) run online: a slot evaluates one candidate, a generation spans `popsize` slots.

`ask()` hands out the generation's candidates one per slot; once `popsize` slots have
been told, their fitnesses go to `CMAEvolutionStrategy.tell` (negated: pycma minimises)
and the next generation is sampled. Normal draws come from the run's own numpy Generator
(pycma's `randn` option), never from numpy's global state, so a run depends on its seed
alone, whatever else runs in the same process. The first mean is uniform in the gene
range, like (1+1)'s first champion; `bounds` keeps candidates in the range.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from embevo.peers import GENE_MAX, GENE_MIN, BestSoFar, require

TYPE = "cma-es"


class _Normals:
    """pycma's `randn(lam, N)` drawn from one seeded Generator (picklable, unlike a lambda)."""

    def __init__(self, seed: int) -> None:
        self.generator = np.random.default_rng(seed)

    def __call__(self, *shape: int) -> np.ndarray:
        return self.generator.standard_normal(shape)


class CMAES:
    """pycma's ask/tell, one candidate per slot. Any key besides these is a pycma option."""

    def __init__(
        self,
        *,
        n_genes: int,
        seed: int,
        sigma0: float = 1.0,
        popsize: int | None = None,
        gene_min: float = GENE_MIN,
        gene_max: float = GENE_MAX,
        **options: Any,
    ) -> None:
        cma = require("cma", TYPE)
        # pycma warns when the candidates it repaired into the bounds come back one by one
        # rather than as one list: harmless here (they come back in order), and noise.
        warnings.filterwarnings("ignore", category=cma.evolution_strategy.InjectionWarning)
        if not (isinstance(sigma0, int | float) and sigma0 > 0):
            raise ValueError(f"sigma0 must be a number > 0, got {sigma0!r}")
        if popsize is not None and (
            isinstance(popsize, bool) or not isinstance(popsize, int) or popsize < 2
        ):
            raise ValueError(f"popsize must be an int >= 2, got {popsize!r}")
        if not gene_max > gene_min:
            raise ValueError(f"gene_max must be > gene_min, got {gene_max!r} <= {gene_min!r}")
        known = cma.CMAOptions()
        reserved = ("seed", "randn", "bounds", "popsize", "verbose")
        for name in options:
            if name not in known or name in reserved:
                raise ValueError(
                    f"unknown key {name!r}: neither a cma-es key (sigma0, popsize, gene_min,"
                    f" gene_max) nor a pycma option (see cma.CMAOptions())"
                    + (" that embevo leaves free" if name in reserved else "")
                )
        normals = _Normals(seed)
        x0 = normals.generator.uniform(gene_min, gene_max, n_genes)
        opts = dict(options)
        opts.update(
            seed=float("nan"),  # pycma must not touch numpy's global generator
            randn=normals,
            bounds=[gene_min, gene_max],
            verbose=-9,
        )
        if popsize is not None:
            opts["popsize"] = popsize
        self.strategy = cma.CMAEvolutionStrategy(x0, float(sigma0), opts)
        self.events = BestSoFar()
        self._generation: list[np.ndarray] = []
        self._fitnesses: list[float] = []
        self._pending: np.ndarray | None = None

    @property
    def sigma(self) -> float:
        """pycma's overall step size."""
        return float(self.strategy.sigma)

    @property
    def popsize(self) -> int:
        return int(self.strategy.popsize)

    def ask(self) -> list[float]:
        if self._pending is None:
            if not self._generation:
                self._generation = list(self.strategy.ask())
                self._fitnesses = []
                self._told: list[np.ndarray] = []
            self._pending = self._generation.pop(0)
        return self._pending.tolist()

    def tell(self, fitness: float) -> str:
        self._told.append(self._pending)
        self._fitnesses.append(-float(fitness))
        self._pending = None
        if not self._generation:
            self.strategy.tell(self._told, self._fitnesses)
        return self.events.event(float(fitness))
