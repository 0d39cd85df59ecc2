"""Algorithms from outside the core: a user's class (`type = "module:Class"`) and the peers.

The protocol a class follows (the standard optimizers of `embevo.peers` follow it too):

- ``Class(n_genes=N, seed=S, **table)``: keyword construction; ``table`` is every other key
  of its ``[algorithms.LABEL]`` table (besides ``type``, ``exchange``, ``migration_every``).
  ``seed`` is an int >= 0 spawned from the experiment's root seed: a class must draw every
  random number from it (never from a global generator) to be deterministic.
- ``ask()``: the genome of the next slot, a sequence of ``n_genes`` finite floats.
- ``tell(fitness)``: that slot's fitness (higher is better); returns one of the events
  ``"initial"`` (a first or fresh champion was evaluated), ``"adopted"`` (the candidate
  became the champion), ``"rejected"``, ``"reevaluated"`` (the champion was run again and
  kept) or ``"restart"`` (the champion was run again and its reign ended).
- Optional: ``sigma`` (a float, recorded per slot; 0 without it), ``candidate_kind``,
  and ``state_dict()`` with a classmethod ``from_state_dict(state)`` (JSON-able plain data).

`External` wraps such an object and derives what the runner needs from the events: the
champion (the genome of the last "initial"/"adopted" slot), its fitness and re-evaluations,
and the hall of fame (every reign, scored by the sum of its fitnesses). A class without
``state_dict`` is checkpointed by *replay*: the checkpoint keeps the fitnesses told so far
and a digest of the genomes asked; a resume builds the class anew from its seed and tells
it the same fitnesses, and refuses to go on (naming the reason) if it asks other genomes,
as a class that is not deterministic for its seed would.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

import numpy as np

from embevo.contract import (
    ENDED_END,
    EVENTS,
    KIND_CHALLENGER,
    KIND_INITIAL,
    OPENS_REIGN,
    REEVALUATES,
    RESTART,
)
from embevo.core.online import HallOfFameEntry, next_reign
from embevo.core.registry import ALGORITHMS
from embevo.errors import EmbevoError
from embevo.plugins import import_object, where_raised

PEERS = {"cma-es": "embevo.peers.cma_es:CMAES", "nevergrad": "embevo.peers.nevergrad_opt:Nevergrad"}
NEEDS_BUDGET = ("nevergrad",)  # the peers whose `budget` is the run's slots
STATE_NAME = "external"  # the `algorithm` of an External's state dict


def is_external(type_name: Any) -> bool:
    """Whether a config `type` names an algorithm outside the core (a peer or an import path)."""
    return isinstance(type_name, str) and (type_name in PEERS or ":" in type_name)


def resolve(type_name: str) -> type:
    """The class a `type` names: a peer (whose package must be installed) or "module:Class"."""
    path = PEERS.get(type_name, type_name)
    module_name, _, attribute = path.partition(":")
    if type_name in PEERS:
        from embevo.peers import require

        require("cma" if type_name == "cma-es" else "nevergrad", type_name)
    cls = import_object(path, f"type {type_name!r}", "'module:Class', e.g. 'my_algo:Search'")
    if cls is None:
        raise EmbevoError(f"type {type_name!r}: module {module_name!r} has no {attribute!r}")
    missing = [name for name in ("ask", "tell") if not callable(getattr(cls, name, None))]
    if not isinstance(cls, type) or missing:
        what = "is not a class" if not isinstance(cls, type) else f"has no {' or '.join(missing)}()"
        raise EmbevoError(
            f"type {type_name!r}: {attribute} {what}; an algorithm class takes n_genes and seed"
            " keywords and has ask() and tell(fitness)"
        )
    return cls


def construct(
    type_name: str, params: dict[str, Any], *, n_genes: int, seed: int, slots: int
) -> Any:
    """A new instance of the class `type_name` names, or a clear error saying why not."""
    cls = resolve(type_name)
    kwargs = dict(params)
    if type_name in NEEDS_BUDGET:
        if "budget" in kwargs:
            raise EmbevoError(f"type {type_name!r}: 'budget' is the run's slots; do not set it")
        kwargs["budget"] = slots
    try:
        return cls(n_genes=n_genes, seed=seed, **kwargs)
    except (TypeError, ValueError) as error:
        keys = ", ".join(["n_genes", "seed", *params]) or "n_genes, seed"
        raise EmbevoError(
            f"type {type_name!r}: {cls.__name__}({keys}) refused its keys:"
            f" {error}{where_raised(error) if type_name not in PEERS else ''}"
        ) from None
    except EmbevoError:
        raise
    except Exception as error:
        raise EmbevoError(
            f"type {type_name!r}: {cls.__name__}(...) raised"
            f" {type(error).__name__}: {error}{where_raised(error)}"
        ) from None


def _checkpoints(obj: Any) -> bool:
    return callable(getattr(obj, "state_dict", None)) and callable(
        getattr(type(obj), "from_state_dict", None)
    )


class External:
    """An algorithm of the protocol above, with what the runner needs derived from its events."""

    algorithm_name = STATE_NAME
    restart_after = None

    def __init__(
        self, type_name: str, params: dict[str, Any], *, n_genes: int, seed: int, slots: int
    ) -> None:
        self.type_name = type_name
        self.params = dict(params)
        self.n_genes = n_genes
        self.seed = seed
        self.slots_total = slots
        self.inner = construct(type_name, params, n_genes=n_genes, seed=seed, slots=slots)
        self._told: list[float] = []  # every fitness told, for a replay
        self._digest = Digest()  # of every genome asked, to check a replay
        self._pending: np.ndarray | None = None
        self._champion: list[float] | None = None
        self._champion_fitness: float | None = None
        self._reign: HallOfFameEntry | None = None
        self._reevaluations = 0
        self._hall: list[HallOfFameEntry] = []  # closed reigns, in the order they closed

    # -- what the runner reads -------------------------------------------------------------

    @property
    def champion(self) -> list[float] | None:
        return None if self._champion is None else list(self._champion)

    @property
    def champion_fitness(self) -> float | None:
        return self._champion_fitness

    @property
    def sigma(self) -> float:
        value = getattr(self.inner, "sigma", 0.0)
        return float(value) if isinstance(value, int | float) and math.isfinite(value) else 0.0

    @property
    def reevaluations(self) -> int:
        return self._reevaluations

    @property
    def slots(self) -> int:
        return len(self._told)

    @property
    def candidate_kind(self) -> str | None:
        if self._pending is None:
            return None
        kind = getattr(self.inner, "candidate_kind", None)
        if isinstance(kind, str):
            return kind
        return KIND_INITIAL if self._champion is None else KIND_CHALLENGER

    @property
    def hall_of_fame(self) -> list[HallOfFameEntry]:
        """Every reign (the reigning one with ended_by None), best score first, earlier first on ties."""
        entries = list(self._hall) + ([self._reign] if self._reign is not None else [])
        return sorted(entries, key=lambda e: (-e.score, e.adopted_at))

    def get_params(self) -> dict[str, Any]:
        return {"n_genes": self.n_genes, "seed": self.seed, **self.params}

    # -- the loop ---------------------------------------------------------------------------

    def _call(self, name: str, *args: Any) -> Any:
        try:
            return getattr(self.inner, name)(*args)
        except EmbevoError:
            raise
        except Exception as error:
            raise EmbevoError(
                f"algorithm {self.type_name!r}: {name}() raised"
                f" {type(error).__name__}: {error}{where_raised(error)}"
            ) from None

    def ask(self) -> list[float]:
        """The inner class's genome for the next slot, checked against the protocol."""
        if self._pending is None:
            raw = self._call("ask")
            try:
                genome = np.array(raw, dtype=np.float64)
            except (TypeError, ValueError):
                genome = None
            if genome is None or genome.shape != (self.n_genes,):
                shape = "" if genome is None else f" of shape {genome.shape}"
                raise EmbevoError(
                    f"algorithm {self.type_name!r}: ask() returned {type(raw).__name__}{shape};"
                    f" expected a sequence of {self.n_genes} floats (n_genes)"
                )
            if not np.all(np.isfinite(genome)):
                raise EmbevoError(
                    f"algorithm {self.type_name!r}: ask() returned a genome with NaN or infinite"
                    f" genes (at {int(np.argmin(np.isfinite(genome)))})"
                )
            self._digest.update(genome.tobytes())
            self._pending = genome
        return self._pending.tolist()

    def tell(self, fitness: float) -> str:
        """Tell the inner class; derive the champion and the hall of fame from its event."""
        if self._pending is None:
            raise EmbevoError(f"algorithm {self.type_name!r}: tell() without a pending ask()")
        fitness = float(fitness)
        event = self._call("tell", fitness)
        if event not in EVENTS:
            raise EmbevoError(
                f"algorithm {self.type_name!r}: tell() returned {event!r}; expected one of"
                f" {', '.join(EVENTS)}"
            )
        if event in REEVALUATES and self._reign is None:
            raise EmbevoError(
                f"algorithm {self.type_name!r}: tell() returned {event!r} at slot"
                f" {len(self._told)} but no champion reigns (a reign starts with 'initial' or"
                " 'adopted')"
            )
        slot = len(self._told)
        self._told.append(fitness)
        genome = self._pending.tolist()
        self._pending = None
        self._reign, closed = next_reign(self._reign, event, genome, fitness, slot)
        if closed is not None:
            self._hall.append(closed)
        if event in OPENS_REIGN:
            self._champion = genome
            self._champion_fitness = fitness
            self._reevaluations = 0
        elif event == RESTART:
            self._champion = None
            self._champion_fitness = None
            self._reevaluations = 0
        elif event in REEVALUATES:
            self._champion_fitness = fitness
            self._reevaluations += 1
        return event

    def finish(self) -> None:
        """End the run: close the reigning entry with "end"."""
        self._reign, closed = next_reign(self._reign, ENDED_END, None, 0.0, len(self._told))
        if closed is not None:
            self._hall.append(closed)

    def take_closed(self) -> list[HallOfFameEntry]:
        """Hand over, and forget, the entries closed since the last call, in the order they
        closed (`embevo.contract.Algorithm.take_closed`)."""
        closed = self._hall
        self._hall = []
        return closed

    # -- checkpoints ------------------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        """Plain data: the class's own state_dict() if it has one, else what a replay needs."""
        state: dict[str, Any] = {
            "algorithm": STATE_NAME,
            "type": self.type_name,
            "params": self.params,
            "n_genes": self.n_genes,
            "seed": self.seed,
            "slots_total": self.slots_total,
            "told": len(self._told),
            "pending_closed": len(self._hall),
        }
        inner = self.inner.state_dict() if _checkpoints(self.inner) else None
        if inner is None:
            state["replay"] = {"fitnesses": list(self._told), "digest": self._digest.hexdigest()}
            return state
        try:
            json.dumps(inner)
        except (TypeError, ValueError) as error:
            raise EmbevoError(
                f"algorithm {self.type_name!r}: state_dict() is not JSON-able plain data ({error})"
            ) from None
        state["inner"] = inner
        state["derived"] = {
            "fitnesses": list(self._told),
            "digest": self._digest.hexdigest(),
            "champion": self._champion,
            "champion_fitness": self._champion_fitness,
            "reevaluations": self._reevaluations,
            "reign": None if self._reign is None else list(self._reign),
            "closed": [list(e) for e in self._hall],
        }
        return state

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> External:
        """Rebuild from `state_dict()`: by the class's own from_state_dict, or by replay."""
        self = cls(
            state["type"],
            state["params"],
            n_genes=state["n_genes"],
            seed=state["seed"],
            slots=state["slots_total"],
        )
        if "inner" in state:
            inner_cls = type(self.inner)
            self.inner = inner_cls.from_state_dict(state["inner"])
            derived = state["derived"]
            self._told = list(derived["fitnesses"])
            self._digest = Digest(derived["digest"])
            self._champion = derived["champion"]
            self._champion_fitness = derived["champion_fitness"]
            self._reevaluations = derived["reevaluations"]
            self._reign = None if derived["reign"] is None else HallOfFameEntry(*derived["reign"])
            self._hall = [HallOfFameEntry(*e) for e in derived["closed"]]
            return self
        replay = state["replay"]
        for fitness in replay["fitnesses"]:
            self.ask()
            self.tell(fitness)
        if self._digest.hexdigest() != replay["digest"]:
            raise EmbevoError(
                f"algorithm {self.type_name!r} cannot resume: told its {len(replay['fitnesses'])}"
                " fitnesses again from its seed, it asked other genomes than the run did (it is"
                " not deterministic for its seed); give it state_dict() and from_state_dict()"
            )
        pending = state["pending_closed"]
        self._hall = self._hall[len(self._hall) - pending :] if pending else []
        return self


class Digest:
    """A chained SHA-256 of the genomes asked: restored from its hex form, it goes on as if
    it had never stopped."""

    def __init__(self, hexdigest: str = "") -> None:
        self._hex = hexdigest or hashlib.sha256(b"").hexdigest()

    def update(self, data: bytes) -> None:
        self._hex = hashlib.sha256(bytes.fromhex(self._hex) + data).hexdigest()

    def hexdigest(self) -> str:
        return self._hex


def make(type_name: str, params: dict[str, Any], *, n_genes: int, seed: int, slots: int) -> Any:
    """A new algorithm of a config's `type`: a core algorithm or an `External`."""
    if is_external(type_name):
        return External(type_name, params, n_genes=n_genes, seed=seed, slots=slots)
    return ALGORITHMS[type_name](n_genes=n_genes, seed=seed, **params)


def rebuild(state: Any) -> Any:
    """The algorithm of a checkpoint's algorithm state, core or external."""
    name = state.get("algorithm") if isinstance(state, dict) else None
    if name == STATE_NAME:
        return External.from_state_dict(state)
    if name not in ALGORITHMS:
        raise ValueError(f"its algorithm state names no known algorithm ({name!r})")
    return ALGORITHMS[name].from_state_dict(state)


def genome_length(data: dict[str, Any]) -> int:
    """The genome length of a config's runs (plain data, as validated): the weights of its
    controller for its robot's sensors and two outputs."""
    from embevo.sim.controllers import controller_spec, spec_genes
    from embevo.sim.robot import get_robot

    robot = get_robot(data["robot"])
    spec = controller_spec(
        data.get("controller", "perceptron"), robot.n_sensors, robot.n_outputs, data.get("hidden")
    )
    return spec_genes(spec)
