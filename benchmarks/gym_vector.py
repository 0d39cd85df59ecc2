"""Gymnasium's vector envs of ``embevo/Maze-v0``: the native one against the sync wrapper.

    .venv/bin/python benchmarks/gym_vector.py --envs 1024 --repeats 5

Robot-steps per second of ``gymnasium.make_vec(..., vectorization_mode=...)`` for
``vector_entry_point`` (one world, one kernel call per step) and ``sync`` (N single envs
stepped one by one), random actions drawn beforehand, and beside them ``embevo bench``'s step
path (``BatchWorld.step`` with a numpy perceptron) on as many robots. Each figure is the
median of ``--repeats`` timed runs (wall clock), the three interleaved, so that their ratios
are measured in the same conditions; the load average is printed with them.
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium
import numpy as np

import embevo.sim  # noqa: F401 (registers embevo/Maze-v0)
from embevo.sim.bench import _free_poses, step_path
from embevo.sim.world import BatchWorld


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, default=1024)
    parser.add_argument("--steps", type=int, default=100, help="steps per timed run")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    n, steps = args.envs, args.steps
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, n, 2)).astype(np.float32)
    envs = {
        mode: gymnasium.make_vec("embevo/Maze-v0", num_envs=n, vectorization_mode=mode)
        for mode in ("vector_entry_point", "sync")
    }

    def env_run(env: gymnasium.vector.VectorEnv) -> None:
        for k in range(steps):
            env.step(actions[k])

    world = BatchWorld("maze", "paper-sim", n)
    world.reset(_free_poses(world.arena, world.robot.radius, n, rng))
    runs = {mode: (lambda e=env: env_run(e)) for mode, env in envs.items()}
    runs["bench step path"] = step_path(world, rng.uniform(-4, 4, (n, world.robot.n_genes)), steps)
    for env in envs.values():
        env.reset(seed=0)
    times: dict[str, list[float]] = {key: [] for key in runs}
    load = [os.getloadavg()[0]]
    for _ in range(max(1, args.repeats)):
        for key, run in runs.items():
            start = time.perf_counter()
            run()
            times[key].append(time.perf_counter() - start)
    load.append(os.getloadavg()[0])
    rate = {key: n * steps / float(np.median(value)) for key, value in times.items()}
    print(f"{n} envs, {steps} steps a run, median of {args.repeats} runs (wall clock),")
    print(f"cores {os.cpu_count()}, load average {load[0]:.1f} -> {load[1]:.1f}")
    for key, value in rate.items():
        print(f"  {key:20s} {value:12,.0f} robot-steps/s  {1e9 / value:9.0f} ns a robot-step")
    native = rate["vector_entry_point"]
    print(f"native / sync: {native / rate['sync']:.1f}x")
    print(f"bench step path / native: {rate['bench step path'] / native:.2f}x")


if __name__ == "__main__":
    main()
