"""The algorithm contract: the names of events, kinds and reign ends, and `Algorithm`.

What the runner, the hall of fame and the analysis read from an algorithm, written once
as a `typing.Protocol` (CPython side: the on-board core in `embevo.core` imports nothing
from here and writes these names as literals, since module constants would cost a board's
heap; `embevo check` and the tests hold the core to them). A user's class needs only the
smaller `UserAlgorithm` (ask/tell, docs/config.md); `embevo.experiment.algorithms.External`
wraps it into a full `Algorithm`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

from embevo.core.online import HallOfFameEntry

# -- what `tell(fitness)` returns ------------------------------------------------------------
INITIAL = "initial"  # a first (or fresh, after a restart) champion was evaluated
ADOPTED = "adopted"  # the candidate became the champion
REJECTED = "rejected"  # the candidate was worse: the champion stays
REEVALUATED = "reevaluated"  # the champion was run again and kept
RESTART = "restart"  # the champion was run again and its reign ended (restart-online)
INACTIVE = "inactive"  # mEDEA: no genome received, the robot waits

EVENTS = (INITIAL, ADOPTED, REJECTED, REEVALUATED, RESTART)  # what a user's class may return
CORE_EVENTS = (*EVENTS, INACTIVE)
OPENS_REIGN = (INITIAL, ADOPTED)  # events that start a new champion's reign
REEVALUATES = (REEVALUATED, RESTART)  # events that evaluate the reigning champion again

# -- `candidate_kind`: what the pending slot evaluates -------------------------------------
KIND_INITIAL = "initial"
KIND_REEVALUATION = "reevaluation"
KIND_CHALLENGER = "challenger"
KIND_MIGRANT = "migrant"  # a genome another robot offered (island model)
KIND_LIFETIME = "lifetime"  # mEDEA: a received genome's lifetime
KIND_INACTIVE = "inactive"  # mEDEA: waiting for a genome
KINDS = (
    KIND_INITIAL,
    KIND_REEVALUATION,
    KIND_CHALLENGER,
    KIND_MIGRANT,
    KIND_LIFETIME,
    KIND_INACTIVE,
)

# -- a hall-of-fame entry's `ended_by` -------------------------------------------------------
ENDED_REPLACED = "replaced"  # a better candidate took its place
ENDED_RESTART = "restart"  # the algorithm restarted from a random genome
ENDED_END = "end"  # the run ended (`finish()`)
ENDED_INACTIVE = "inactive"  # mEDEA: its lifetime ended without a genome received
ENDED_BY = (ENDED_REPLACED, ENDED_RESTART, ENDED_END, ENDED_INACTIVE)


@runtime_checkable
class UserAlgorithm(Protocol):
    """What a class named by a config's `type = "module:Class"` must provide.

    Built as ``Class(n_genes=N, seed=S, **params)``; optional: ``sigma``,
    ``candidate_kind``, ``state_dict()`` with a classmethod ``from_state_dict(state)``."""

    def ask(self) -> Sequence[float]:
        """The genome of the next slot: `n_genes` finite floats (the same until `tell`)."""
        ...

    def tell(self, fitness: float) -> str:
        """That slot's fitness (higher is better); returns one of `EVENTS`."""
        ...


@runtime_checkable
class Algorithm(Protocol):
    """What the runner, the hall of fame and the analysis read from a live algorithm: every
    core algorithm and `External` (a user's class or a peer, wrapped) follow it."""

    algorithm_name: str  # the name its state dict carries

    def ask(self) -> Sequence[float] | None:
        """The genome of the next slot (None: mEDEA, inactive)."""
        ...

    def tell(self, fitness: float) -> str:
        """That slot's fitness; returns one of `CORE_EVENTS`."""
        ...

    def finish(self) -> None:
        """End the run: close the reigning entries with `ENDED_END`."""
        ...

    def take_closed(self) -> list[HallOfFameEntry]:
        """Hand over, and forget, the hall-of-fame entries closed since the last call.

        The algorithm never reads them again, so a run goes on the same after; the caller
        (the runner's database) keeps them."""
        ...

    def get_params(self) -> dict[str, Any]:
        """Every constructor keyword with its value."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """The whole state as JSON-able plain data (rebuilt by `from_state_dict`)."""
        ...

    @property
    def champion(self) -> list[float] | None: ...

    @property
    def champion_fitness(self) -> float | None: ...

    @property
    def sigma(self) -> float: ...

    @property
    def reevaluations(self) -> int: ...

    @property
    def slots(self) -> int: ...

    @property
    def candidate_kind(self) -> str | None: ...

    @property
    def hall_of_fame(self) -> list[HallOfFameEntry]:
        """Every entry still held (reigning ones with ended_by None), best first."""
        ...


@runtime_checkable
class TaskLike(Protocol):
    """What a task names (`embevo.sim.tasks`; a config's `task = "module:Class"`, built with
    no arguments): its reward hook, defaults, fitness and what the world keeps for it.
    Subclassing `embevo.sim.tasks.Task` gives every member but ``reward``."""

    name: str
    description: str
    arena: str
    robot: str
    fitness_name: str
    senses: tuple[str, ...]

    @property
    def reward(self) -> Any:
        """A numba function ``reward(state, i, step) -> float``."""
        ...

    def fitness_range(self, evaluation_steps: int) -> tuple[float, float]:
        """The range ``(lo, hi)`` of a slot's fitness."""
        ...

    def reset(self, world: Any, robots: Any = None) -> None:
        """Re-lay the world's objects for a new start of ``robots`` (None: all)."""
        ...
