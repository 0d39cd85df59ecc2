"""Batches: runs alive in memory from chunk to chunk.

A batch (a swarm's robots always in one) keeps its algorithms and its `BatchWorld` (each
robot in its own copy of the arena, or all sharing one for a swarm) from chunk to chunk;
they are rebuilt from the database only when a run starts or resumes. A `Worker` holds the
batches of one process or Ray actor.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from embevo.experiment import algorithms, compiled_core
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
from embevo.experiment.swarm import SwarmBatch


class IndependentBatch:
    """Runs with one robot each, every one in its own copy of the arena, stepped as one batch.

    The batch's core (1+1)-online and (1+1)-restart-online runs are asked and told together
    by their compiled twin (`embevo.experiment.compiled_core`, bit-identical to the core);
    every other algorithm goes through its own ask() and tell()."""

    compiled = True  # False: every run through the core's ask() and tell() (for comparisons)

    def __init__(self, config: ExperimentConfig, chunks: list[RunChunk]) -> None:
        self.config = config
        self.chunks = chunks
        self.slot = chunks[0].slot
        self.algorithms = [rebuild_algorithm(c.state["algorithm"]) for c in chunks]
        self.world = make_world(config, chunks)
        self.n_genes = algorithms.genome_length(config.data)
        self.twinned = [
            i for i, a in enumerate(self.algorithms) if self.compiled and compiled_core.covers(a)
        ]
        self.twin = None  # the live state of the runs `twinned` (their entries in `algorithms`
        # keep the state they were rebuilt in, and serve only to make the twin)
        if self.twinned:
            self.twin = compiled_core.CompiledAlgorithms([self.algorithms[i] for i in self.twinned])

    @property
    def done(self) -> bool:
        return self.slot >= self.config["slots"]

    def advance(self) -> list[ChunkResult]:
        """The next chunk of every run of the batch."""
        config, chunks, twin, twinned = self.config, self.chunks, self.twin, self.twinned
        start, end = chunk_span(config, self.slot)
        recovery, evaluation = config["recovery_steps"], config["evaluation_steps"]
        in_twin = set(twinned)
        own = [(i, a) for i, a in enumerate(self.algorithms) if i not in in_twin]
        rows: list[list[tuple]] = [[] for _ in chunks]
        genomes = np.empty((len(chunks), self.n_genes))
        if twin is not None:
            rows_f, rows_i = twin.new_rows(end - start)
            asked = twin.ask()
        slots = range(start, end)
        if twin is not None and not own:  # every run in the twin: a slot, then one call
            for slot in slots:
                fitness = run_slot(self.world, asked, recovery, evaluation)
                asked = twin.tell(fitness, rows_f, rows_i, slot - start, slot + 1 < end)
            slots = range(0)
        for slot in slots:
            if twin is not None:
                genomes[twinned] = asked
            kinds = []
            for i, algo in own:
                genomes[i] = algo.ask()
                kinds.append(algo.candidate_kind)
            fitness = run_slot(self.world, genomes, recovery, evaluation)
            if twin is not None:
                told = fitness[twinned]
                asked = twin.tell(told, rows_f, rows_i, slot - start, slot + 1 < end)
            for (i, algo), kind in zip(own, kinds, strict=True):
                f = float(fitness[i])
                rows[i].append(slot_row(chunks[i].run_id, slot, kind, f, algo.tell(f), algo))
        live = list(self.algorithms)
        # The twin's states are made afresh (lists of its arrays' values; only the params
        # dict, never changed, is shared), as is every world state (`robot_state`).
        own_state = [False] * len(chunks)
        for b, i in enumerate(self.twinned):
            own_state[i] = True
            rows[i] = compiled_core.slot_rows(chunks[i].run_id, start, rows_f[b], rows_i[b])
            live[i] = twin.run(b)
        self.slot = end
        after = self.world.get_state()
        return [
            finish_chunk(
                chunk,
                algo,
                rows[i],
                end,
                end == config["slots"],
                {"world": robot_state(after, i)},
                after["poses"][i].tolist(),
                own_state=own_state[i],
            )
            for i, (chunk, algo) in enumerate(zip(chunks, live, strict=True))
        ]


def make_batch(config: ExperimentConfig, chunks: list[RunChunk]) -> Any:
    if config["robots"] > 1:
        return SwarmBatch(config, sorted(chunks, key=lambda c: c.robot))
    return IndependentBatch(config, chunks)


class Worker:
    """Some batches, alive for the whole run: `step()` advances each by one chunk."""

    def __init__(self, config: ExperimentConfig, groups: list[list[RunChunk]]) -> None:
        # The config was checked once, by the process that made or opened the experiment:
        # a worker trusts it (the code it names is imported where it is first used).
        self.batches = [make_batch(config, g) for g in _split_swarms(config, groups)]

    @property
    def done(self) -> bool:
        return all(b.done for b in self.batches)

    def step(self) -> list[list[ChunkResult]] | None:
        """One chunk of every unfinished batch (a list of results per batch: each list is
        saved whole, by one `Store.save_progress`), or None when every batch is done."""
        out = [b.advance() for b in self.batches if not b.done]
        return out or None


def _split_swarms(config: ExperimentConfig, groups: list[list[RunChunk]]) -> list[list[RunChunk]]:
    """A group of several swarms is one batch per swarm (each shares its own arena)."""
    if config["robots"] <= 1:
        return groups
    out = []
    for group in groups:
        swarms: dict[tuple[str, int | None], list[RunChunk]] = {}
        for c in group:
            swarms.setdefault((c.label, c.swarm), []).append(c)
        out.extend(swarms.values())
    return out
