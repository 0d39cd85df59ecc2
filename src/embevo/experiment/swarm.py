"""Several robots in one arena, each with its own on-board algorithm, sharing genomes.

A swarm is one run of an experiment with `robots > 1`: its robots share an arena (they see
and bump into each other) and a radio (a robot hears the robots within `radio_range`).
How they share genomes is the algorithm's `exchange`:

- "none": isolated islands; each robot evolves alone (but still meets the others).
- "island": every `migration_every` slots each robot sends its champion to the robots in
  range; a receiver takes the best champion offered as its next challenger (a "migrant").
- mEDEA (type "medea"): every step each active robot broadcasts its genome; at the end of
  a lifetime (a slot) a robot runs a mutated copy of one genome it heard, picked uniformly.

A robot out of energy (`world.alive` false, docs/sim.md) takes no part in either exchange,
neither sending nor hearing, until it gets energy back.

Every slot also records each robot's *lineage*: the robot in which the ancestry of the
genome it runs began (its own index at the start and after a restart; a migrant's or a
parent's lineage when it adopts one), to plot how lineages spread.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from embevo.core.island import propose
from embevo.experiment import algorithms
from embevo.experiment.chunks import (
    ChunkResult,
    RunChunk,
    chunk_span,
    finish_chunk,
    make_world,
    rebuild_algorithm,
    robot_state,
    slot_row,
)
from embevo.experiment.config import ExperimentConfig
from embevo.experiment.stepping import run_slot

INACTIVE = -1  # the lineage recorded for a robot that ran nothing


class SwarmBatch:
    """The robots of one swarm (sorted by robot index), alive in memory from chunk to chunk."""

    def __init__(self, config: ExperimentConfig, members: list[RunChunk]) -> None:
        self.config = config
        self.members = members
        self.slot = members[0].slot
        self.spec = config.algorithms[members[0].label]
        self.n_genes = algorithms.genome_length(config.data)
        self.algos = [rebuild_algorithm(m.state["algorithm"]) for m in members]
        self.lineage = [int(m.state["lineage"]) for m in members]
        # the lineage of a pending proposal
        self.offered = [m.state.get("offered") for m in members]
        self.world = make_world(config, members, shared=True)

    @property
    def done(self) -> bool:
        return self.slot >= self.config["slots"]

    def advance(self) -> list[ChunkResult]:
        """The next chunk of every robot of the swarm."""
        from embevo.sim.radio import neighbours

        config, members, algos, world = self.config, self.members, self.algos, self.world
        lineage, offered, spec = self.lineage, self.offered, self.spec
        start, end = chunk_span(config, self.slot)
        rows: list[list[tuple]] = [[] for _ in members]
        lineage_rows: list[list[tuple[int, int, int]]] = [[] for _ in members]
        recovery, evaluation = config["recovery_steps"], config["evaluation_steps"]
        radio = config["radio_range"]
        medea = spec["type"] == "medea"
        for slot in range(start, end):
            genomes = np.zeros((len(members), self.n_genes))
            active = np.ones(len(members), dtype=bool)
            kinds = []
            for i, algo in enumerate(algos):
                genome = algo.ask()
                kinds.append(algo.candidate_kind)
                if genome is None:
                    active[i] = False
                else:
                    genomes[i] = genome
                lineage_rows[i].append(
                    (members[i].run_id, slot, lineage[i] if active[i] else INACTIVE)
                )
            if medea:
                fitness, heard = _run_broadcasting(
                    world, genomes, active, recovery, evaluation, radio, neighbours
                )
                new_lineage = list(lineage)
                for j, algo in enumerate(algos):
                    for i in np.flatnonzero(heard[:, j]):
                        algo.receive(int(i), genomes[i])
                    event = algo.tell(float(fitness[j]))
                    if event == "adopted":
                        new_lineage[j] = lineage[algo.last_parent]
                    rows[j].append(
                        slot_row(members[j].run_id, slot, kinds[j], float(fitness[j]), event, algo)
                    )
                lineage[:] = new_lineage
            else:
                fitness = run_slot(world, genomes, recovery, evaluation)
                for i, algo in enumerate(algos):
                    event = algo.tell(float(fitness[i]))
                    if event == "adopted" and kinds[i] == "migrant":
                        lineage[i] = offered[i]
                    elif event == "restart":
                        lineage[i] = i
                    if kinds[i] == "migrant":
                        offered[i] = None
                    rows[i].append(
                        slot_row(members[i].run_id, slot, kinds[i], float(fitness[i]), event, algo)
                    )
                if spec["exchange"] == "island" and (slot + 1) % spec["migration_every"] == 0:
                    _migrate(algos, lineage, offered, _hears(world, radio, neighbours))
        self.slot = end
        after = world.get_state()
        return [
            finish_chunk(
                member,
                algo,
                rows[i],
                end,
                end == config["slots"],
                {"lineage": lineage[i], "offered": offered[i], "world": swarm_state(after, i)},
                after["poses"][i].tolist(),
                lineage_rows[i],
            )
            for i, (member, algo) in enumerate(zip(members, algos, strict=True))
        ]


def swarm_state(world_state: dict[str, np.ndarray], i: int) -> dict[str, Any]:
    """Robot `i`'s part of a shared world's state, as JSON-able plain data: its own rows,
    and whole the rows of the arena the swarm shares (its items: one row for all), which
    every robot's checkpoint holds alike (`make_world` takes them from the first)."""
    n = len(world_state["poses"])
    own = {key: value for key, value in world_state.items() if len(value) == n}
    shared = {key: value.tolist() for key, value in world_state.items() if len(value) != n}
    return {**robot_state(own, i), **shared}


def _hears(world: Any, radio: float, neighbours: Any) -> np.ndarray:
    """`hears[i, j]`: robot j hears robot i now, both in range and with energy left (a
    robot out of energy takes no part in the exchange until it gets energy back)."""
    alive = world.alive
    return neighbours(world.poses, radio) & alive[:, None] & alive[None, :]


def _migrate(algos: list[Any], lineage: list[int], offered: list[Any], hears: np.ndarray) -> None:
    """Island model: each robot offers its champion to those in range; a receiver takes the
    best champion offered (the lowest robot index on ties) as its next challenger."""
    champions = [(a.champion, a.champion_fitness) for a in algos]
    for j, algo in enumerate(algos):
        best = None
        for i in np.flatnonzero(hears[:, j]):
            fitness = champions[i][1]
            if fitness is not None and (best is None or fitness > champions[best][1]):
                best = int(i)
        if best is not None:
            propose(algo, champions[best][0])
            offered[j] = lineage[best]


def _run_broadcasting(
    world: Any,
    genomes: np.ndarray,
    active: np.ndarray,
    recovery: int,
    evaluation: int,
    radio: float,
    neighbours: Any,
) -> tuple[np.ndarray, np.ndarray]:
    """One mEDEA lifetime, step by step: inactive robots stand still and stay silent; an
    active robot's genome reaches every robot in range at any step. Returns the fitness
    of each robot and `heard[i, j]`: robot j heard robot i."""
    n = len(genomes)
    fitness = np.zeros(n)
    heard = np.zeros((n, n), dtype=bool)
    world.reset_controllers()  # a new lifetime starts from rest (an Elman network's context)
    for step in range(recovery + evaluation):
        if step == recovery:
            world.begin_evaluation()  # a user fitness's `start` and `step` count from here
        outputs = world.controller_outputs(genomes)
        outputs[~active] = 0.0
        _, _, reward = world.step(outputs)
        if step >= recovery:
            fitness += np.where(active, reward, 0.0)
        heard |= _hears(world, radio, neighbours) & active[:, None]  # an active robot sends
    return fitness, heard
