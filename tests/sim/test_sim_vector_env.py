"""The native Gymnasium vector env: what N single envs give, from one world and one kernel call."""

from __future__ import annotations

import subprocess
import sys

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode

import embevo.sim  # noqa: F401 (registers embevo/Maze-v0)
from embevo.errors import EmbevoError
from embevo.sim.gym_env import MazeVectorEnv

KWARGS = {"sensor_noise": 0.03, "motor_noise": 0.05, "max_steps": 6, "arena": "loop"}


def _pair(
    n: int, **kwargs: object
) -> tuple[gymnasium.vector.VectorEnv, gymnasium.vector.VectorEnv]:
    mode = "vector_entry_point"
    native = gymnasium.make_vec("embevo/Maze-v0", num_envs=n, vectorization_mode=mode, **kwargs)
    sync = gymnasium.make_vec("embevo/Maze-v0", num_envs=n, vectorization_mode="sync", **kwargs)
    return native, sync


def _differences(a: tuple, b: tuple) -> list:
    """The items of two step (or reset) results that differ; all of them when the lengths do."""
    if len(a) != len(b):
        return [(a, b)]
    return [(x, y) for x, y in zip(a, b, strict=True) if not data_equivalence(x, y, exact=True)]


def test_make_vec_gives_the_native_env_with_its_autoreset_mode_and_time_limit() -> None:
    native, _ = _pair(3)
    assert isinstance(native.unwrapped, MazeVectorEnv)
    assert native.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert native.spec.max_episode_steps == 500
    assert gymnasium.make("embevo/Maze-v0").spec.max_episode_steps == 500
    obs, _ = native.reset(seed=0)
    assert obs.shape == (3, 8) and native.observation_space.contains(obs)
    assert native.action_space.shape == (3, 2)


def test_vector_env_equals_the_sync_wrapper_of_single_envs_step_by_step() -> None:
    """Seeds as Gymnasium's (an int, a list, None going on), noise, autoreset at the next
    step, partial resets by mask and a named start pose: observations, rewards, flags and
    infos identical."""
    n = 5
    native, sync = _pair(n, **KWARGS)
    rng = np.random.default_rng(1)
    resets = [
        {"seed": 7},
        {"seed": [3, None, 11, 4, 2]},
        {"options": {"reset_mask": np.array([True, False, True, False, False])}},
        {"seed": None},
        {"options": {"pose": "2", "reset_mask": np.array([False, True, False, False, True])}},
    ]
    for reset in resets:
        options = reset.get("options")
        seed = reset.get("seed")
        same_reset = _differences(  # each env its own copy of the options
            native.reset(seed=seed, options=dict(options) if options else None),
            sync.reset(seed=seed, options=dict(options) if options else None),
        )
        assert same_reset == [], reset
        for step in range(9):  # past max_steps: some or all copies reset on their own
            actions = rng.uniform(-1.2, 1.2, (n, 2)).astype(np.float32)
            assert _differences(native.step(actions), sync.step(actions)) == [], (reset, step)
    native.close()
    sync.close()


def test_an_env_name_with_its_module_needs_no_import_of_embevo_first() -> None:
    code = (
        "import sys, gymnasium\n"
        "env = gymnasium.make('embevo.sim:embevo/Maze-v0')\n"
        "envs = gymnasium.make_vec('embevo.sim:embevo/Maze-v0', num_envs=2,"
        " vectorization_mode='vector_entry_point')\n"
        "print(type(envs.unwrapped).__name__, env.spec.max_episode_steps)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["MazeVectorEnv", "500"]


def test_vector_env_refuses_bad_input_in_one_line() -> None:
    with pytest.raises(EmbevoError, match="num_envs: expected a positive int"):
        MazeVectorEnv(num_envs=0)
    with pytest.raises(EmbevoError, match="render_mode"):
        MazeVectorEnv(num_envs=2, render_mode="rgb_array")
    env = MazeVectorEnv(num_envs=2)
    with pytest.raises(EmbevoError, match="first reset resets every copy"):
        env.reset(options={"reset_mask": np.array([True, False])})
    env.reset(seed=1)
    with pytest.raises(EmbevoError, match=r"actions: expected shape \(2, 2\)"):
        env.step(np.zeros(2))
    with pytest.raises(EmbevoError, match="reset_mask"):
        env.reset(options={"reset_mask": np.array([1, 0])})
    with pytest.raises(EmbevoError, match="seed: expected"):
        env.reset(seed=[1, 2, 3])
