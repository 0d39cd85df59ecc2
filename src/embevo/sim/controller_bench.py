"""``embevo bench --controllers``: what each controller costs the slot path, per robot-step
and per weight, beside the paper's perceptron.

Two figures per controller, in CPU time on one thread (set ``NUMBA_NUM_THREADS=1`` too),
each robot in its own copy of the maze, random genomes in [-4, 4]:

* ``slot_ns_per_robot_step``: a whole slot (60 recovery + 60 evaluation steps) through
  :meth:`BatchWorld.run_slot`: simulation and controller together;
* ``controller_ns_per_robot_step``: the controller part alone: the slot path's own controller
  hook called in a compiled loop over the robots, on the readings they had at the end of a
  slot; ``controller_ns_per_weight`` divides it by the genome length, and
  ``per_weight_vs_perceptron`` is that over the perceptron's (1.0: the perceptron's speed per
  weight).

The controllers take turns within each repeat (perceptron, mlp-8, ..., then again), so that
a change of the machine's load falls on all of them alike; a figure is the median over the
repeats, each at least ``min_time`` CPU seconds.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from embevo.sim import kernels as K
from embevo.sim.arena import DEFAULT_ARENA, load_arena
from embevo.sim.bench import timed_calls
from embevo.sim.controllers import controller_hook, controller_spec
from embevo.sim.robot import DEFAULT_ROBOT, get_robot

CONTROLLERS = (("perceptron", None), ("mlp", [8]), ("mlp", [8, 8]), ("elman", [6]))
RECOVERY_STEPS = 60
EVALUATION_STEPS = 60


def _hook_loop(hook: Any) -> Any:
    """A compiled loop calling ``hook`` for every robot, ``reps`` times, on borrowed bundles
    as the slot drivers do (so that no call counts references)."""

    @njit(error_model="numpy")
    def loop(genomes: np.ndarray, state: K.State, reps: int) -> float:
        genomes, state = K.borrow(genomes), K.borrow(state)
        out = np.empty(2)
        total = 0.0  # used, so that the calls are not optimised away
        for _ in range(reps):
            for i in range(genomes.shape[0]):
                hook(genomes, state, i, out)
                total += out[0]
        return total

    return loop


def _cpu_ns_per_item(run: Callable[[], Any], items: int, min_time: float) -> float:
    """CPU nanoseconds per item of ``run()`` (``items`` items a call), over >= min_time s."""
    calls, elapsed = timed_calls(run, min_time, clock=time.process_time)
    return elapsed * 1e9 / (calls * items)


def controller_costs(
    n_robots: int = 100, min_time: float = 0.3, repeats: int = 5, seed: int = 0
) -> dict[str, Any]:
    """Per controller: genes, the whole slot's and the controller part's CPU ns per
    robot-step (medians over interleaved repeats, with their ranges), the controller part per
    weight and its ratio to the perceptron's. Compiling (or loading) comes first, untimed."""
    from embevo.sim.world import BatchWorld

    arena = load_arena(DEFAULT_ARENA)
    robot = get_robot(DEFAULT_ROBOT)
    rng = np.random.default_rng(seed)
    poses = np.array([arena.random_free_pose(rng, robot.radius) for _ in range(n_robots)])
    steps = RECOVERY_STEPS + EVALUATION_STEPS
    cases = {}
    for kind, hidden in CONTROLLERS:
        world = BatchWorld(arena, robot, n_robots, controller=kind, hidden=hidden, parallel=False)
        world.reset(poses)
        genomes = rng.uniform(-4.0, 4.0, (n_robots, world.n_genes))
        world.run_slot(genomes, RECOVERY_STEPS, EVALUATION_STEPS)  # compile (or load) first
        spec = controller_spec(kind, robot.n_sensors, 2, hidden)
        hook = K.perceptron_controller if kind == "perceptron" else controller_hook(spec)
        loop = _hook_loop(hook)
        state = world._state  # the robots' memory and readings as the slot left them
        reps = max(1, 20_000 // n_robots)
        loop(genomes, state, 1)
        name = kind + ("" if not hidden else "-" + "x".join(map(str, hidden)))
        cases[name] = (world, genomes, loop, state, reps)
    slot: dict[str, list[float]] = {name: [] for name in cases}
    part: dict[str, list[float]] = {name: [] for name in cases}
    load_before = os.getloadavg()
    for _ in range(max(1, repeats)):
        for name, (world, genomes, loop, state, reps) in cases.items():
            slot[name].append(
                _cpu_ns_per_item(
                    lambda w=world, g=genomes: w.run_slot(g, RECOVERY_STEPS, EVALUATION_STEPS),
                    n_robots * steps,
                    min_time,
                )
            )
            part[name].append(
                _cpu_ns_per_item(
                    lambda f=loop, g=genomes, s=state, r=reps: f(g, s, r), n_robots * reps, min_time
                )
            )
    out: dict[str, Any] = {}
    for name, (world, *_rest) in cases.items():
        controller = float(np.median(part[name]))
        out[name] = {
            "genes": world.n_genes,
            "slot_ns_per_robot_step": round(float(np.median(slot[name])), 1),
            "slot_range": [round(min(slot[name]), 1), round(max(slot[name]), 1)],
            "controller_ns_per_robot_step": round(controller, 1),
            "controller_range": [round(min(part[name]), 1), round(max(part[name]), 1)],
            "controller_ns_per_weight": round(controller / world.n_genes, 3),
        }
    base = out["perceptron"]["controller_ns_per_weight"]
    for row in out.values():
        row["per_weight_vs_perceptron"] = round(row["controller_ns_per_weight"] / base, 3)
    out["conditions"] = {
        "robots": n_robots,
        "repeats": repeats,
        "min_time_cpu_s": min_time,
        "numba_num_threads": os.environ.get("NUMBA_NUM_THREADS", "(not set)"),
        "load_average_before": [round(x, 2) for x in load_before],
        "load_average_after": [round(x, 2) for x in os.getloadavg()],
        "cpu_count": os.cpu_count(),
    }
    return out
