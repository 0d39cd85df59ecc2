"""BatchWorld: slot path == step path, determinism, noise streams, twins of the core."""

from __future__ import annotations

import numpy as np
import pytest

from embevo.core.controller import Perceptron
from embevo.core.fitness import obstacle_avoidance
from embevo.errors import EmbevoError
from embevo.sim import BatchWorld, get_robot, load_arena
from embevo.sim import kernels as K

MAZE = load_arena("maze")
PAPER = get_robot("paper-sim")


def free_poses(n: int, seed: int, arena=MAZE) -> np.ndarray:
    rng = np.random.default_rng(seed)
    poses: list = []
    while len(poses) < n:  # spaced out, so the same poses also work in a shared arena
        p = arena.random_free_pose(rng, PAPER.radius)
        if all(np.hypot(p.x - q.x, p.y - q.y) >= 2.5 * PAPER.radius for q in poses):
            poses.append(p)
    return np.array(poses)


def genomes(n: int, seed: int, robot=PAPER) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-4, 4, (n, robot.n_genes))


def step_path(world: BatchWorld, g: np.ndarray, recovery: int, evaluation: int, core: bool):
    """The slot driven from Python through step(), outputs from the core or compiled perceptron."""
    brains = []
    for row in g:
        p = Perceptron(world.robot.n_sensors, 2)
        p.set_weights(list(row))
        brains.append(p)
    fitness = np.zeros(world.n_robots)
    path = [world.poses]
    for step in range(recovery + evaluation):
        if core:
            outputs = np.array(
                [list(b.forward(list(r))) for b, r in zip(brains, world.readings, strict=True)]
            )
        else:
            outputs = world.perceptron_outputs(g)
        _, _, reward = world.step(outputs)
        if step >= recovery:
            fitness += reward
        path.append(world.poses)
    return fitness, np.stack(path, axis=1)


@pytest.mark.parametrize(
    ("n", "shared", "noise"),
    [(1, False, 0.0), (3, False, 0.05), (12, False, 0.05), (5, True, 0.0), (5, True, 0.05)],
)
def test_slot_path_is_bit_identical_to_the_step_path(n: int, shared: bool, noise: float) -> None:
    g = genomes(n, 1)
    poses = free_poses(n, 2)
    seeds = list(range(100, 100 + n))
    kwargs = {"shared": shared, "sensor_noise": noise, "motor_noise": noise, "noise_seeds": seeds}
    slot = BatchWorld(MAZE, PAPER, n, **kwargs)
    slot.reset(poses)
    fit, traj = slot.run_slot(g, 20, 40, trajectory=True)
    manual = BatchWorld(MAZE, PAPER, n, **kwargs)
    manual.reset(poses)
    fit2, traj2 = step_path(manual, g, 20, 40, core=False)
    assert traj.shape == (n, 61, 3)
    assert np.array_equal(traj, traj2) and np.array_equal(fit, fit2)
    assert np.array_equal(slot.readings, manual.readings)
    assert np.any(fit > 0)
    # The core's plain-Python perceptron gives the same outputs, hence the same run.
    core = BatchWorld(MAZE, PAPER, n, **kwargs)
    core.reset(poses)
    fit3, traj3 = step_path(core, g, 20, 40, core=True)
    assert np.array_equal(fit3, fit) and np.array_equal(traj3, traj)


def test_run_slot_continues_from_where_the_robot_is_and_scores_evaluation_only() -> None:
    world = BatchWorld(MAZE, PAPER, 2)
    world.reset(MAZE.poses[:2])
    g = genomes(2, 3)
    fit, traj = world.run_slot(g, 10, 0, trajectory=True)
    assert np.all(fit == 0.0)
    fit2, traj2 = world.run_slot(g, 0, 10, trajectory=True)
    assert np.array_equal(traj2[:, 0], traj[:, -1])  # no reset between slots
    assert np.array_equal(world.poses, traj2[:, -1])
    assert isinstance(world.run_slot(g, 1, 1), np.ndarray)


def test_a_robots_results_do_not_depend_on_its_batch() -> None:
    # Robot k with seed s alone (serial kernel) and inside a batch of 12 (parallel kernel).
    n = 12
    poses, g = free_poses(n, 5), genomes(n, 6)
    seeds = [np.random.SeedSequence(1000 + i) for i in range(n)]
    batch = BatchWorld(MAZE, PAPER, n, sensor_noise=0.1, motor_noise=0.1, noise_seeds=seeds)
    batch.reset(poses)
    fit_batch, traj_batch = batch.run_slot(g, 30, 30, trajectory=True)
    for k in (0, 7, 11):
        alone = BatchWorld(
            MAZE, PAPER, 1, sensor_noise=0.1, motor_noise=0.1,
            noise_seeds=[np.random.SeedSequence(1000 + k)],
        )  # fmt: skip
        alone.reset(poses[k : k + 1])
        fit, traj = alone.run_slot(g[k : k + 1], 30, 30, trajectory=True)
        assert fit[0] == fit_batch[k] and np.array_equal(traj[0], traj_batch[k])


def test_noise_is_deterministic_under_a_seed_and_changes_with_it() -> None:
    def run(seed: int, n: int = 4) -> tuple[np.ndarray, np.ndarray]:
        world = BatchWorld(
            MAZE, PAPER, n, sensor_noise=0.05, motor_noise=0.1,
            noise_seeds=[seed * 10 + i for i in range(n)],
        )  # fmt: skip
        world.reset(free_poses(n, 8))
        return world.run_slot(genomes(n, 9), 30, 30, trajectory=True)

    a, b, c = run(1), run(1), run(2)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[1], c[1])
    quiet = BatchWorld(MAZE, PAPER, 4)
    quiet.reset(free_poses(4, 8))
    assert not np.array_equal(quiet.run_slot(genomes(4, 9), 30, 30, trajectory=True)[1], a[1])
    # Default streams (noise_seeds=None) are reproducible too, and robot i's is that of
    # SeedSequence(0).spawn(n)[i] whatever the world's size (made once per process).
    worlds = [BatchWorld(MAZE, PAPER, 2, sensor_noise=0.1) for _ in range(2)]
    assert np.array_equal(worlds[0].reset(MAZE.poses[:2]), worlds[1].reset(MAZE.poses[:2]))
    spawned = [s.generate_state(1, dtype=np.uint64)[0] for s in np.random.SeedSequence(0).spawn(9)]
    for n in (9, 3):
        assert np.array_equal(BatchWorld(MAZE, PAPER, n).get_state()["noise"], spawned[:n])
    some = BatchWorld(MAZE, PAPER, 9, noise_seeds=list(range(9)))
    some.seed_noise(None, [4, 7])
    state = some.get_state()["noise"]
    assert state[4] == spawned[4] and state[7] == spawned[7] and state[0] != spawned[0]


def test_sensor_noise_is_gaussian_with_the_given_sigma_and_clipped() -> None:
    world = BatchWorld(load_arena("open"), PAPER, 1, sensor_noise=0.1, noise_seeds=[4])
    samples = np.array([world.reset([(1.0, 1.0, 0.0)])[0] for _ in range(400)]).ravel()
    assert samples.max() == 1.0 and samples.min() >= 0.0  # 1 = nothing in range, clipped
    # Readings are 1 - |N(0, 0.1)| in effect: the mean of the clipped part is known.
    assert np.mean(1.0 - samples) == pytest.approx(0.1 * np.sqrt(2 / np.pi) / 2, rel=0.15)


def test_compiled_perceptron_and_fitness_equal_the_core_definitions() -> None:
    rng = np.random.default_rng(12)
    for robot in (PAPER, get_robot("bioloid")):
        g = rng.uniform(-4, 4, (50, robot.n_genes))
        readings = rng.uniform(0, 1, (50, robot.n_sensors))
        compiled = K.perceptron_batch(g, readings)
        for i in range(50):
            p = Perceptron(robot.n_sensors, 2)
            p.set_weights(list(g[i]))
            assert np.max(np.abs(np.array(p.forward(list(readings[i]))) - compiled[i])) <= 1e-12
    for _ in range(500):
        vt, vr = rng.uniform(-1.5, 1.5, 2)
        readings = rng.uniform(-0.2, 1.2, 8)
        assert (
            abs(K.fitness(vt, vr, readings) - obstacle_avoidance(vt, vr, list(readings))) <= 1e-12
        )


def test_step_rewards_equal_the_core_fitness_of_measured_speeds_and_new_readings() -> None:
    world = BatchWorld(MAZE, PAPER, 6, motor_noise=0.2)
    world.reset(MAZE.poses)
    rng = np.random.default_rng(1)
    for _ in range(40):
        readings, speeds, rewards = world.step(rng.uniform(-1, 1, (6, 2)))
        for i in range(6):
            expected = obstacle_avoidance(speeds[i, 0], speeds[i, 1], list(readings[i]))
            assert abs(rewards[i] - expected) <= 1e-12
        assert np.array_equal(readings, world.readings)


def test_bad_inputs_are_embevo_errors() -> None:
    world = BatchWorld(MAZE, PAPER, 2)
    with pytest.raises(EmbevoError, match="reset"):
        world.step(np.zeros((2, 2)))
    world.reset(MAZE.poses[:2])
    with pytest.raises(EmbevoError, match=r"outputs: expected shape \(2, 2\)"):
        world.step(np.zeros((3, 2)))
    with pytest.raises(EmbevoError, match="finite"):
        world.step(np.full((2, 2), np.nan))
    with pytest.raises(EmbevoError, match=r"genomes: expected shape \(2, 18\)"):
        world.run_slot(np.zeros((2, 16)), 1, 1)
    with pytest.raises(EmbevoError, match="recovery_steps"):
        world.run_slot(np.zeros((2, 18)), -1, 1)
    with pytest.raises(EmbevoError, match="noise_seeds"):
        BatchWorld(MAZE, PAPER, 2, noise_seeds=[1])
    with pytest.raises(EmbevoError, match="unknown robot"):
        get_robot("r2d2")
    with pytest.raises(EmbevoError, match="n_robots"):
        BatchWorld(MAZE, PAPER, 0)


def test_one_thread_threads_and_the_choice_by_work_size_give_the_same_results(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from embevo.sim import world as world_module

    n = 16
    poses, g = free_poses(n, 13), genomes(n, 14)
    results = []
    for parallel in (False, True, None):
        world = BatchWorld(MAZE, PAPER, n, motor_noise=0.05, parallel=parallel)
        world.reset(poses)
        fits = [world.run_slot(g, 5, 10 + 400 * (k % 2)) for k in range(6)]  # small, large
        results.append((np.array(fits), world.poses))
    for fits, poses_now in results[1:]:
        assert np.array_equal(fits, results[0][0]) and np.array_equal(poses_now, results[0][1])
    # The choice: threads for a slot of THREADS_MIN_WORK robot-steps or more, whatever the load.
    monkeypatch.setattr(world_module, "thread_count", lambda: 2)
    monkeypatch.setattr("os.getloadavg", lambda: (9.0, 9.0, 9.0))
    world = BatchWorld(MAZE, PAPER, n)
    big = -(-world_module.THREADS_MIN_WORK // n)  # steps that make the work
    assert world._use_threads(big) and not world._use_threads(big - 1)
    assert not BatchWorld(MAZE, PAPER, world_module.PARALLEL_MIN_ROBOTS - 1)._use_threads(10**6)
    monkeypatch.setattr(world_module, "thread_count", lambda: 1)
    assert not world._use_threads(big)


def test_a_world_set_back_to_a_state_goes_on_exactly_as_before():
    from embevo.sim import BatchWorld, get_robot, load_arena

    world = BatchWorld(
        load_arena("maze"),
        get_robot("paper-sim"),
        3,
        sensor_noise=0.05,
        motor_noise=0.05,
        noise_seeds=[1, 2, 3],
    )
    world.reset(np.array([[0.3, 1.0, 1.0], [0.8, 2.7, 0.0], [1.5, 0.3, 3.0]]))
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(40, 3, 2))
    for a in actions[:10]:
        world.step(a)
    saved = world.get_state()
    first = [world.step(a) for a in actions[10:]]
    world.set_state(saved)
    again = [world.step(a) for a in actions[10:]]
    for (r1, s1, w1), (r2, s2, w2) in zip(first, again, strict=True):
        assert np.array_equal(r1, r2) and np.array_equal(s1, s2) and np.array_equal(w1, w2)
    with pytest.raises(EmbevoError, match="poses"):
        world.set_state({**saved, "poses": np.zeros((2, 3))})
