"""Shared arenas for swarms: the radio model, non-overlapping starts, the field, PettingZoo."""

from __future__ import annotations

import json

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from embevo.errors import EmbevoError
from embevo.sim import BatchWorld, get_robot, list_arenas, load_arena
from embevo.sim.arena import ArenaError
from embevo.sim.pettingzoo_env import MultiMazeEnv
from embevo.sim.radio import free_start_poses, neighbours


def test_neighbours_is_the_disc_model_through_walls() -> None:
    poses = np.array([[0.0, 0.0, 0.0], [0.3, 0.4, 1.0], [1.0, 0.0, 2.0], [0.0, 0.5, 0.0]])
    hears = neighbours(poses, 0.5)
    expected = np.array(
        [
            [False, True, False, True],
            [True, False, False, True],  # 0.3 from 3: hears it
            [False, False, False, False],  # 0.806 from 1: out of range
            [True, True, False, False],
        ]
    )
    assert hears.dtype == bool and np.array_equal(hears, expected)
    assert np.array_equal(neighbours(poses[:, :2], 0.5), expected)  # (n, 2) works too
    assert not neighbours(poses, 0.0).any()  # never hears itself
    assert neighbours(poses[:1], 10.0).shape == (1, 1)
    # walls do not block radio: two robots either side of the field's south partition (x = 4)
    field = load_arena("field")
    assert neighbours(np.array([[3.8, 1.0, 0], [4.2, 1.0, 0]]), 0.5).all(
        where=~np.eye(2, dtype=bool)
    )
    assert field.is_free(3.8, 1.0, 0.05) and field.is_free(4.2, 1.0, 0.05)


def test_neighbours_matches_a_loop_on_random_swarms() -> None:
    rng = np.random.default_rng(3)
    poses = rng.uniform(0, 8, (50, 3))
    hears = neighbours(poses, 1.5)
    for i in range(50):
        for j in range(50):
            d = np.hypot(*(poses[i, :2] - poses[j, :2]))
            assert hears[i, j] == (i != j and d <= 1.5)


@pytest.mark.parametrize(
    ("poses", "radio_range", "what"),
    [
        (np.zeros((3, 4)), 1.0, "poses"),
        (np.zeros(3), 1.0, "poses"),
        (np.zeros((3, 3)), -1.0, "radio_range"),
        (np.zeros((3, 3)), float("nan"), "radio_range"),
        (np.zeros((3, 3)), True, "radio_range"),
    ],
)
def test_neighbours_rejects_bad_input(poses: np.ndarray, radio_range: float, what: str) -> None:
    with pytest.raises(EmbevoError, match=what):
        neighbours(poses, radio_range)


def test_free_start_poses_are_free_separated_and_seeded() -> None:
    field = load_arena("field")
    a = free_start_poses(field, 50, np.random.default_rng(7), 0.05, 0.2)
    b = free_start_poses("field", 50, np.random.default_rng(7), 0.05, 0.2)
    assert a.shape == (50, 3) and np.array_equal(a, b)
    assert field.free_mask(a[:, :2], 0.05).all()
    d = np.hypot(*(a[:, None, :2] - a[None, :, :2]).transpose(2, 0, 1)) + np.eye(50) * 9
    assert d.min() >= 0.2
    assert np.all(np.abs(a[:, 2]) <= np.pi)
    # the default separation is 2 radii: robots may touch, never overlap
    c = free_start_poses("open", 30, np.random.default_rng(1), 0.1)
    dc = np.hypot(*(c[:, None, :2] - c[None, :, :2]).transpose(2, 0, 1)) + np.eye(30) * 9
    assert dc.min() >= 0.2


def test_free_start_poses_gives_up_naming_the_arena() -> None:
    with pytest.raises(ArenaError, match=r"arena 'open': placed only \d+ of 500 robots"):
        free_start_poses("open", 500, np.random.default_rng(0), 0.1)
    for kwargs, what in (
        ({"n": 0}, "n:"),
        ({"radius": 0.0}, "radius"),
        ({"min_separation": 0.05}, "min_separation"),
    ):
        args = {"n": 5, "radius": 0.05} | kwargs
        with pytest.raises(EmbevoError, match=what):
            free_start_poses("field", rng=np.random.default_rng(0), **args)


def test_field_is_shipped_and_holds_50_robots_that_never_overlap() -> None:
    assert "field" in list_arenas()
    field = load_arena("field")
    xmin, ymin, xmax, ymax = field.bounds
    assert (xmax - xmin, ymax - ymin) == (8.0, 8.0) and field.pose_names == list("123456")
    robot = get_robot("paper-sim")
    rng = np.random.default_rng(11)
    world = BatchWorld(field, robot, 50, shared=True, motor_noise=0.05)
    world.reset(free_start_poses(field, 50, rng, robot.radius))
    genomes = rng.uniform(-4, 4, (50, robot.n_genes))
    poses = [world.poses]
    for _ in range(100):  # the step path, then the slot path: 200 steps in all
        world.step(np.clip(world.perceptron_outputs(genomes) + rng.normal(0, 0.3, (50, 2)), -1, 1))
        poses.append(world.poses)
    _, trajectory = world.run_slot(genomes, 50, 50, trajectory=True)
    all_poses = np.concatenate([np.array(poses), trajectory.transpose(1, 0, 2)])
    assert all_poses.shape == (202, 50, 3)
    moved = np.hypot(*(all_poses[-1, :, :2] - all_poses[0, :, :2]).T)
    assert np.median(moved) > 0.1  # they do go places
    off_diagonal = np.eye(50) * 9
    closest = []
    for frame in all_poses:
        xy = frame[:, :2]
        d = np.hypot(*(xy[:, None] - xy[None, :]).transpose(2, 0, 1)) + off_diagonal
        closest.append(d.min())
        assert field.free_mask(xy, robot.radius - 1e-6).all()
    assert min(closest) >= 2 * robot.radius - 1e-9
    assert sum(c < 2 * robot.radius + 1e-4 for c in closest) >= 3  # they do bump into each other


def test_pettingzoo_parallel_api() -> None:
    env = MultiMazeEnv(n_robots=6, max_steps=30, sensor_noise=0.02, motor_noise=0.02)
    parallel_api_test(env, num_cycles=40)
    assert env.agents == [] and env.possible_agents[-1] == "robot_5"
    obs, infos = env.reset(seed=2)
    assert set(obs) == set(env.possible_agents) == set(infos)
    space = env.observation_space("robot_0")
    assert space.dtype == np.float32 and space.shape == (8,) and space.contains(obs["robot_0"])
    assert env.action_space("robot_3").shape == (2,)
    assert env.state().shape == (6, 3) and env.state().dtype == np.float32


def test_pettingzoo_is_deterministic_for_a_seed() -> None:
    def episode(seed: int) -> list[np.ndarray]:
        env = MultiMazeEnv(arena="field", n_robots=8, max_steps=25, motor_noise=0.1)
        obs, _ = env.reset(seed=seed)
        actions_rng = np.random.default_rng(99)
        seen = [np.stack([obs[a] for a in env.possible_agents])]
        while env.agents:
            actions = {a: actions_rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
            obs, rewards, _, truncations, _ = env.step(actions)
            seen.append(np.stack([obs[a] for a in env.possible_agents]))
            assert all(0.0 <= r <= 1.0 for r in rewards.values())
        assert all(truncations.values()) and len(seen) == 26
        return seen

    a, b, c = episode(5), episode(5), episode(6)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c, strict=True))


def test_pettingzoo_options_errors_and_render() -> None:
    env = MultiMazeEnv(
        arena="maze", n_robots=6, max_steps=2, render_mode="rgb_array", render_size=96
    )
    arena = load_arena("maze")
    obs, infos = env.reset(options={"poses": arena.poses})
    assert infos["robot_3"]["pose"][:2] == pytest.approx([3.35, 1.0])
    frame = env.render()
    assert frame is not None and frame.shape == (96, 96, 3) and frame.dtype == np.uint8
    with pytest.raises(EmbevoError, match="missing robot_5"):
        env.step({f"robot_{i}": np.zeros(2) for i in range(5)})
    with pytest.raises(EmbevoError, match="unknown robot_9"):
        env.step({f"robot_{i}": np.zeros(2) for i in (*range(6), 9)})
    with pytest.raises(EmbevoError, match=r"actions\['robot_0'\]: expected shape \(2,\)"):
        env.step({f"robot_{i}": np.zeros(3) for i in range(6)})
    with pytest.raises(EmbevoError, match="agent: expected one of"):
        env.action_space("robot_6")
    for _ in range(2):
        env.step({a: np.ones(2) for a in env.agents})
    with pytest.raises(EmbevoError, match="call reset"):
        env.step({})
    for kwargs, what in (
        ({"n_robots": 0}, "n_robots"),
        ({"max_steps": 1.5}, "max_steps"),
        ({"render_mode": "human"}, "render_mode"),
    ):
        with pytest.raises(EmbevoError, match=what):
            MultiMazeEnv(**kwargs)
    with pytest.raises(TypeError):
        MultiMazeEnv("field")  # keyword-only


def test_cli_bench_swarm(capsys: pytest.CaptureFixture[str]) -> None:
    from embevo.cli.main import main

    args = ["bench", "--swarm", "--sizes", "4", "--min-time", "0.01", "--repeats", "1"]
    assert main([*args, "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert set(result) == {"slot.4", "step.4", "conditions", "ns_per_robot_step"}
    assert result["slot.4"] > 0
    assert result["conditions"]["shared"] is True and result["conditions"]["arena"] == "field"
    assert main(args) == 0
    assert "sharing 'field'" in capsys.readouterr().out
