"""The kernels' shape: plugged-in hooks, the robots' cell list, borrowed bundles, the warm-up."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from embevo.errors import EmbevoError
from embevo.sim import BatchWorld, free_start_poses, get_robot, load_arena
from embevo.sim import kernels as K
from embevo.sim import world as world_module

PAPER = get_robot("paper-sim")
FIELD = load_arena("field")


@njit(cache=False)
def _speed_and_step_reward(state: K.State, i: int, step: int) -> float:
    return state.speeds[i, 0] + float(step)


@njit(cache=False)
def _straight_controller(genomes: np.ndarray, state: K.State, i: int, out: np.ndarray):
    out[0] = genomes[i, 0]
    out[1] = 0.0


# One set of plugged-in drivers for the two tests below (each driver compiles at its first
# call, seconds of CPU): the reward is the robot's speed plus the step's index, which the
# first test reads with the robots moving and the second with them standing still.
PLUGGED = K.compile_drivers(_straight_controller, _speed_and_step_reward, cache=False, suffix="_t")


def test_plugged_in_reward_and_controller_drive_every_path() -> None:
    drivers = PLUGGED
    n = 4
    poses = np.array([[0.3, 1.0, 1.0], [0.8, 2.7, 0.0], [1.5, 0.3, 3.0], [0.3, 1.0, 1.0]])
    g = np.zeros((n, PAPER.n_genes))
    g[:, 0] = [1.0, 0.5, -0.25, 0.0]
    slot = BatchWorld("maze", PAPER, n, drivers=drivers)
    slot.reset(poses)
    fit = slot.run_slot(g, 3, 5)
    stepped = BatchWorld("maze", PAPER, n, drivers=drivers)
    stepped.reset(poses)
    total = np.zeros(n)
    for step in range(8):
        _, speeds, rewards = stepped.step(np.column_stack([g[:, 0], np.zeros(n)]))
        # the plugged reward, not the fitness (`step`: the steps since the reset)
        assert np.array_equal(rewards, speeds[:, 0] + float(step))
        total += speeds[:, 0] + float(step - 3) if step >= 3 else 0.0  # the slot's step index
    assert np.array_equal(fit, total) and np.array_equal(slot.poses, stepped.poses)
    moved = fit - (0 + 1 + 2 + 3 + 4)  # the scored steps' indices in the evaluation period
    assert moved[3] == 0.0 and moved[0] > moved[1] > 0.0  # speed 0, 1 and 0.5 of v_max
    threads = BatchWorld("maze", PAPER, n, drivers=drivers, parallel=True)
    threads.reset(poses)
    assert np.array_equal(threads.run_slot(g, 3, 5), fit)


def test_a_reward_sees_the_step_of_the_slot_and_the_shared_path_too() -> None:
    drivers = PLUGGED  # robots standing still (genomes of zeros): the reward is the step's
    for shared in (False, True):
        world = BatchWorld("field", PAPER, 2, shared=shared, drivers=drivers)
        world.reset(np.array([[1.0, 1.0, 0.0], [3.0, 3.0, 0.0]]))
        # The scored steps' indices in the evaluation period: 0 + 1 + 2.
        assert world.run_slot(np.zeros((2, PAPER.n_genes)), 2, 3).tolist() == [3.0, 3.0]
        world.reset(np.array([[1.0, 1.0, 0.0], [3.0, 3.0, 0.0]]))
        assert world.step(np.zeros((2, 2)))[2].tolist() == [0.0, 0.0]
        assert world.step(np.zeros((2, 2)))[2].tolist() == [1.0, 1.0]  # steps since reset


def test_the_default_hooks_compiled_again_give_the_same_runs() -> None:
    drivers = K.compile_drivers(
        K.perceptron_controller, K.obstacle_avoidance, cache=False, suffix="_again"
    )
    rng = np.random.default_rng(3)
    poses = free_start_poses(FIELD, 12, rng, PAPER.radius, 2.5 * PAPER.radius)
    g = rng.uniform(-4, 4, (12, PAPER.n_genes))
    runs = []
    for d in (None, drivers):
        world = BatchWorld(FIELD, PAPER, 12, shared=True, motor_noise=0.1, drivers=d)
        world.reset(poses)
        runs.append(world.run_slot(g, 10, 20, trajectory=True))
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])


@pytest.mark.parametrize("n", [60, 150])
def test_the_cell_list_finds_what_a_scan_of_all_robots_finds(
    n: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    rng = np.random.default_rng(n)
    poses = free_start_poses(FIELD, n, rng, PAPER.radius)  # touching allowed: crowded
    g = rng.uniform(-4, 4, (n, PAPER.n_genes))
    results = []
    for threshold in (world_module.HASH_MIN_ROBOTS, n + 1):
        monkeypatch.setattr(world_module, "HASH_MIN_ROBOTS", threshold)
        world = BatchWorld(FIELD, PAPER, n, shared=True, sensor_noise=0.02, motor_noise=0.05)
        assert world._crowd.hashed == (threshold <= n)
        first = world.reset(poses)
        fit, traj = world.run_slot(g, 10, 30, trajectory=True)
        results.append((first, fit, traj, world.readings))
    for a, b in zip(*results, strict=True):
        assert np.array_equal(a, b)


def test_cells_cover_the_widest_search_and_grow_with_the_swarm() -> None:
    small = BatchWorld(FIELD, PAPER, 60, shared=True)._crowd
    big = BatchWorld(FIELD, PAPER, 2000, shared=True)._crowd
    reach = 2 * PAPER.radius + max(PAPER.sensor_ranges)
    assert 1.0 / small.inv_h >= reach and 1.0 / big.inv_h >= reach
    assert small.nx * small.ny <= 4 * 60 + 16 and len(big.cell_start) > len(small.cell_start)
    assert not BatchWorld(FIELD, PAPER, 60)._crowd.shared  # independent: no cell list at all
    assert len(BatchWorld(FIELD, PAPER, 60)._crowd.cell_start) == 1


def test_borrow_keeps_the_data_and_drops_the_owner() -> None:
    @njit
    def total(bundle: K.State) -> float:
        b = K.borrow(bundle)
        b.pos[0, 0] += 1.0  # writes reach the caller's array
        return b.pos.sum() + b.readings.sum() + b.speeds.sum()

    state = K.State(
        pos=np.ones((2, 3)), readings=np.ones((2, 8)), speeds=np.zeros((2, 2)),
        rng=np.zeros(2, dtype=np.uint64), start=np.zeros((2, 3)), memory=np.zeros((2, 1)),
    )  # fmt: skip
    assert total(state) == 7.0 + 16.0 and state.pos[0, 0] == 2.0


def test_swarm_arena_keeps_the_fields_density() -> None:
    from embevo.sim.bench import SWARM_ROBOTS_PER_FIELD, swarm_arena

    assert swarm_arena(50) is not None and swarm_arena(50).name == "field"
    for n in (500, 1024):
        arena = swarm_arena(n)
        xmin, ymin, xmax, ymax = arena.bounds
        tiles = (xmax - xmin) * (ymax - ymin) / 64.0
        assert arena.n_walls == tiles * FIELD.n_walls
        assert 0.8 < n / tiles / SWARM_ROBOTS_PER_FIELD < 1.25
        assert arena.free_mask(np.array([[8.5, 0.5], [8.0, 0.5]]), PAPER.radius).tolist() == [
            True,
            False,  # the rooms' shared side is a wall
        ]


@pytest.mark.parametrize(("shared", "parallel"), [(False, False), (False, True), (True, False)])
def test_a_slot_run_in_pieces_ends_as_one_run(shared: bool, parallel: bool) -> None:
    n = 10
    rng = np.random.default_rng(8)
    poses = free_start_poses(FIELD, n, rng, PAPER.radius, 2.5 * PAPER.radius)
    g = rng.uniform(-4, 4, (n, PAPER.n_genes))
    kwargs = {"shared": shared, "sensor_noise": 0.05, "motor_noise": 0.1, "parallel": parallel}
    whole = BatchWorld(FIELD, PAPER, n, noise_seeds=list(range(n)), **kwargs)
    whole.reset(poses)
    fit, traj = whole.run_slot(g, 7, 20, trajectory=True)
    parts = BatchWorld(FIELD, PAPER, n, noise_seeds=list(range(n)), **kwargs)
    parts.reset(poses)
    sums, pieces = np.zeros(n), []
    for start, stop in ((0, 3), (3, 3), (3, 11), (11, 27)):
        sums, t = parts.run_slot_part(g, 7, start, stop, sums, trajectory=True)
        assert t.shape == (n, stop - start + 1, 3) and np.array_equal(
            t[:, 0], pieces[-1][:, -1] if pieces else traj[:, 0]
        )
        pieces.append(t)
    assert np.array_equal(sums, fit) and np.any(fit > 0)
    assert np.array_equal(np.concatenate([t[:, 1:] for t in pieces], axis=1), traj[:, 1:])
    assert np.array_equal(parts.readings, whole.readings)
    with pytest.raises(EmbevoError, match="stop"):
        parts.run_slot_part(g, 7, 5, 4, sums)
    with pytest.raises(EmbevoError, match="fitness"):
        parts.run_slot_part(g, 7, 0, 1, np.zeros(n + 1))


def test_warm_fills_the_cache_that_a_later_process_loads() -> None:
    """In the cache this suite runs with (numba's own, or NUMBA_CACHE_DIR's), which the
    install's `python -m embevo.sim.warm` filled: a later process finds every kernel of the
    default paths there (no miss). Where the cache was cold (the kernels edited since), the
    first process compiles them ("compiled and cached") and the next one loads them."""
    command = [sys.executable, "-m", "embevo.sim.warm", "--no-tasks"]  # the tasks': tests/sim
    done = subprocess.run(command, capture_output=True, text=True, check=True)
    if "compiled and cached" in done.stdout:
        done = subprocess.run(command, capture_output=True, text=True, check=True)
    assert "were already cached" in done.stdout
    assert any(Path(K.slot_independent.stats.cache_path).glob("*slot_independent*.nbi"))


def test_the_sign_split_tanh_is_libms_tanh_bit_for_bit() -> None:
    @njit(cache=False)
    def both(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a, b = np.empty_like(x), np.empty_like(x)
        for k in range(x.shape[0]):
            a[k], b[k] = K._tanh(x[k]), math.tanh(x[k])
        return a, b

    rng = np.random.default_rng(3)
    x = np.concatenate(
        [rng.normal(0.0, scale, 20_000) for scale in (1e-300, 1e-9, 0.3, 1.0, 4.0, 12.0, 30.0)]
        + [np.array([0.0, -0.0, 5e-324, -5e-324, 2.0**-55, 22.0, -22.0, np.inf, -np.inf])]
    )
    ours, libm = both(x)
    assert np.array_equal(ours.view(np.uint64), libm.view(np.uint64))
