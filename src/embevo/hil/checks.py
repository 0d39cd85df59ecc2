"""What an honest board can say: the checks on every value a HIL board sends.

The parser (`protocol.parse_line`) makes sure a line is well formed; these functions make
sure it makes sense for the run, before the host applies, logs or acknowledges it. A value
no honest board can send (NaN or an infinity, a fitness outside [0, evaluation steps], a
genome of the wrong length, a gene out of the gene range, an unknown event) raises
`BoardLied`, which names the line, the value and what was expected.

The bounds follow from the core: a step's fitness term is in [0, 1], so a slot's fitness
is in [0, evaluation_steps] and a hall-of-fame score (a sum over its evaluations) in
[0, evaluations * evaluation_steps]; the controller's outputs are tanh values in [-1, 1];
both `bounds` modes keep every gene in [gene_min, gene_max], and sigma stays in
[sigma_min, sigma_max] (the core's defaults unless the run's parameters say otherwise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from embevo.contract import (
    ENDED_END,
    ENDED_REPLACED,
    ENDED_RESTART,
    EVENTS,
    KIND_CHALLENGER,
    KIND_INITIAL,
    KIND_REEVALUATION,
)
from embevo.hil.protocol import BoardLied, printable
from embevo.parameters import PARAMETERS

# The core's defaults (the parameter table's) of the parameters that bound a board's values.
CORE_DEFAULTS = {
    k: PARAMETERS[k].default for k in ("gene_min", "gene_max", "sigma_min", "sigma_max")
}

KINDS = (KIND_INITIAL, KIND_CHALLENGER, KIND_REEVALUATION)  # what a board's (1+1) asks
ENDED_BY = (ENDED_REPLACED, ENDED_RESTART, ENDED_END)


@dataclass(frozen=True)
class Limits:
    """The ranges of one run's values (see `limits_for`)."""

    slots: int
    evaluation_steps: int
    n_genes: int
    n_outputs: int
    gene_min: float
    gene_max: float
    sigma_min: float
    sigma_max: float
    hall_of_fame_size: int | None


def limits_for(settings: Any) -> Limits:
    """The limits of a `HilSettings` run (its algorithm's parameters, or the core's defaults)."""
    params = {**CORE_DEFAULTS, **settings.algorithm_params()}
    return Limits(
        slots=settings.slots,
        evaluation_steps=settings.evaluation_steps,
        n_genes=int(params["n_genes"]),
        n_outputs=settings.shape()[1],
        gene_min=float(params["gene_min"]),
        gene_max=float(params["gene_max"]),
        sigma_min=float(params["sigma_min"]),
        sigma_max=float(params["sigma_max"]),
        hall_of_fame_size=settings.hall_of_fame_size,
    )


def number(where: str, value: float | None, low: float, high: float) -> float:
    """`value` if it is a finite number in [low, high], else `BoardLied` naming `where`."""
    if value is None or not math.isfinite(value) or not low <= value <= high:
        raise BoardLied(
            f"the board lied: {where} is {value!r} (expected a number in [{low:g}, {high:g}])"
        )
    return value


def word(where: str, value: str, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise BoardLied(
            f"the board lied: {where} is {printable(value, 40)!r} (expected one of {', '.join(allowed)})"
        )
    return value


def end(
    where: str,
    limits: Limits,
    *,
    kind: str,
    event: str,
    fitness: float | None,
    sigma: float | None,
    reevaluations: int,
    champion_fitness: float | None,
) -> None:
    """An END line's values."""
    word(f"{where} kind", kind, KINDS)
    word(f"{where} event", event, EVENTS)
    number(f"{where} fitness", fitness, 0.0, limits.evaluation_steps)
    number(f"{where} sigma", sigma, limits.sigma_min, limits.sigma_max)
    if reevaluations < 0:
        raise BoardLied(
            f"the board lied: {where} re-evaluations is {reevaluations} (expected >= 0)"
        )
    if champion_fitness is not None:
        number(f"{where} champion fitness", champion_fitness, 0.0, limits.evaluation_steps)


def outputs(where: str, limits: Limits, values: list[float | None]) -> list[float]:
    """An OUT line's motor outputs."""
    if len(values) != limits.n_outputs:
        raise BoardLied(
            f"the board lied: {where} has {len(values)} outputs (expected {limits.n_outputs})"
        )
    return [number(f"{where} output {k + 1}", v, -1.0, 1.0) for k, v in enumerate(values)]


def genome(where: str, limits: Limits, genes: list[float | None]) -> list[float]:
    if len(genes) != limits.n_genes:
        raise BoardLied(
            f"the board lied: {where} has {len(genes)} genes (expected {limits.n_genes})"
        )
    return [
        number(f"{where} gene {k + 1}", g, limits.gene_min, limits.gene_max)
        for k, g in enumerate(genes)
    ]


def hall_of_fame(limits: Limits, entries: list[dict[str, Any]]) -> None:
    """The HOF lines' entries (best first), against the run's limits."""
    size = limits.hall_of_fame_size
    if size is not None and len(entries) > size:
        raise BoardLied(
            f"the board lied: it sent {len(entries)} hall-of-fame entries (at most {size} are kept)"
        )
    for k, entry in enumerate(entries):
        where = f"HOF line {k + 1}"
        evaluations = entry["evaluations"]
        if not 1 <= evaluations <= limits.slots:
            raise BoardLied(
                f"the board lied: {where} evaluations is {evaluations} (expected 1 to {limits.slots})"
            )
        if not 0 <= entry["adopted_at"] < limits.slots:
            raise BoardLied(
                f"the board lied: {where} adopted at slot {entry['adopted_at']}"
                f" (expected 0 to {limits.slots - 1})"
            )
        word(f"{where} end of reign", entry["ended_by"], ENDED_BY)
        number(f"{where} score", entry["score"], 0.0, evaluations * limits.evaluation_steps)
        genome(where, limits, entry["genome"])


def final(limits: Limits, slots: int, champion_fitness: float | None, genes: list) -> None:
    """The FINAL line: the slot count, the champion's fitness and genome."""
    if slots != limits.slots:
        raise BoardLied(f"the board lied: FINAL says {slots} slots (expected {limits.slots})")
    number("FINAL champion fitness", champion_fitness, 0.0, limits.evaluation_steps)
    genome("FINAL champion", limits, genes)
