"""The standard optimizers beside (1+1), run online: one candidate per slot, no reset.

Each is an algorithm of the small protocol that `embevo.experiment.algorithms` documents
(keyword constructor with `n_genes` and `seed`, `ask()`, `tell(fitness) -> event`), so the
runner drives them exactly like a user's class: `type = "cma-es"` (`cma_es.CMAES`, pycma)
and `type = "nevergrad"` (`nevergrad_opt.Nevergrad`). Both need the optional extra
`embevo[peers]`. Neither has a `state_dict`: a resumed run is rebuilt by replaying the
fitnesses told so far from its seed (a pickled pycma object does not go on bit for bit in
another process).
"""

from __future__ import annotations

import importlib
from types import ModuleType

from embevo.errors import EmbevoError
from embevo.parameters import PARAMETERS

INSTALL = "pip install 'embevo[peers]'"
# The gene range's defaults are the parameter table's (the core's), not restated here.
GENE_MIN: float = PARAMETERS["gene_min"].default
GENE_MAX: float = PARAMETERS["gene_max"].default


def require(module: str, type_name: str) -> ModuleType:
    """Import an optional optimizer package, or refuse with the command that installs it."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise EmbevoError(
            f"type = {type_name!r} needs the package '{module}', which is not installed: {INSTALL}"
        ) from None


class BestSoFar:
    """The events of an optimizer that keeps no champion of its own: the best candidate
    evaluated so far reigns; a better one is "adopted", any other "rejected"."""

    def __init__(self) -> None:
        self.best: float | None = None

    def event(self, fitness: float) -> str:
        if self.best is None:
            self.best = fitness
            return "initial"
        if fitness > self.best:
            self.best = fitness
            return "adopted"
        return "rejected"
