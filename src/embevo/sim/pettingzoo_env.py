"""The PettingZoo face of the simulator: ``MultiMazeEnv``, N robots sharing one arena.

A :class:`pettingzoo.ParallelEnv` (every live agent acts at every step): agents ``robot_0`` ..
``robot_{N-1}``, all in one :class:`BatchWorld` with ``shared=True``, so they see each other
with their sensors and bump into each other. Per agent, the observation is its sensor
readings (float32 Box in [0, 1]^S), the action its two outputs (float32 Box in [-1, 1]^2) and
the reward the step's fitness (what the world computes: the task's reward, ``task="avoid"``
by default, the paper's obstacle avoidance; ``"forage"``, ``"phototaxis"``, ``"explore"`` or
``"module:Class"`` as a config's ``task``, whose arena and robot are the defaults, the
``field`` for 'avoid'; or ``fitness="module:function"`` as in `embevo.sim.gym_env`); never
terminated, all truncated together after ``max_steps`` steps::

    env = MultiMazeEnv(arena="field", n_robots=20, render_mode="rgb_array")
    observations, infos = env.reset(seed=1)
    while env.agents:
        actions = {agent: env.action_space(agent).sample() for agent in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from embevo.errors import EmbevoError
from embevo.sim import DEFAULT_MAX_STEPS
from embevo.sim.arena import Arena
from embevo.sim.radio import free_start_poses
from embevo.sim.robot import RobotSpec
from embevo.sim.tasks import DEFAULT_TASK

DEFAULT_SWARM_ARENA = "field"
DEFAULT_N_ROBOTS = 10
START_SEPARATION_RADII = 2.5  # random starts: centres at least 2.5 radii apart (a gap between rims)


class MultiMazeEnv(ParallelEnv):
    """``n_robots`` robots of ``robot`` sharing ``arena``, from random non-overlapping poses.

    ``reset(seed=...)`` seeds the env's generator, which draws the start poses (uniform over
    free space, centres at least 2.5 radii apart) and one noise stream per robot, so the same
    seed and the same actions give the same episode. ``reset(options={"poses": (n, 3)})``
    starts from given poses (x, y, heading in radians) instead; other option keys are ignored.
    Infos give each robot's ``pose`` and measured normalised ``speeds``; :meth:`state` is all
    poses, ``(n, 3)`` float32.
    """

    metadata = {"render_modes": ["rgb_array"], "name": "embevo_multimaze_v0", "render_fps": 10}

    def __init__(
        self,
        *,
        arena: Arena | str | None = None,
        robot: RobotSpec | str | None = None,
        n_robots: int = DEFAULT_N_ROBOTS,
        max_steps: int = DEFAULT_MAX_STEPS,
        sensor_noise: float = 0.0,
        motor_noise: float = 0.0,
        fitness: Any = None,
        task: Any = None,
        render_mode: str | None = None,
        render_size: int = 400,
    ) -> None:
        from embevo.sim.world import BatchWorld

        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EmbevoError(f"render_mode: expected 'rgb_array' or None, got {render_mode!r}")
        for label, value in (("n_robots", n_robots), ("max_steps", max_steps)):
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
                raise EmbevoError(f"{label}: expected a positive int, got {value!r}")
        from embevo.sim.gym_env import task_world

        if arena is None and (task is None or task == DEFAULT_TASK):
            arena = DEFAULT_SWARM_ARENA  # the paper's maze is small for a swarm
        self.task, self.arena, self.robot = task_world(arena, robot, task)
        self.n_robots = int(n_robots)
        self.max_steps = int(max_steps)
        self.render_mode = render_mode
        self.render_size = render_size
        self.world = BatchWorld(
            self.arena,
            self.robot,
            self.n_robots,
            shared=True,
            sensor_noise=sensor_noise,
            motor_noise=motor_noise,
            fitness=fitness,
            task=self.task,
        )
        self.possible_agents = [f"robot_{i}" for i in range(self.n_robots)]
        self.agents: list[str] = []
        self._index = {agent: i for i, agent in enumerate(self.possible_agents)}
        s = self.world.readings.shape[1]
        self.observation_spaces = {
            a: spaces.Box(0.0, 1.0, shape=(s,), dtype=np.float32) for a in self.possible_agents
        }
        self.action_spaces = {
            a: spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32) for a in self.possible_agents
        }
        self.state_space = spaces.Box(-np.inf, np.inf, shape=(self.n_robots, 3), dtype=np.float32)
        self._rng = np.random.default_rng()
        self._steps = 0

    def observation_space(self, agent: str) -> spaces.Box:
        """One robot's readings: float32 Box [0, 1]^S (the same object at every call)."""
        return self.observation_spaces[self._agent(agent)]

    def action_space(self, agent: str) -> spaces.Box:
        """One robot's two outputs: float32 Box [-1, 1]^2 (the same object at every call)."""
        return self.action_spaces[self._agent(agent)]

    def _agent(self, agent: str) -> str:
        if agent not in self._index:
            raise EmbevoError(
                f"agent: expected one of robot_0..robot_{self.n_robots - 1}, got {agent!r}"
            )
        return agent

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Place all robots (random non-overlapping poses or ``options["poses"]``); observe."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        poses = (options or {}).get("poses")
        if poses is None:
            poses = free_start_poses(
                self.arena,
                self.n_robots,
                self._rng,
                self.robot.radius,
                START_SEPARATION_RADII * self.robot.radius,
            )
        self.world.seed_noise(
            [int(s) for s in self._rng.integers(0, 2**63, size=self.n_robots, dtype=np.int64)]
        )
        readings = self.world.reset(poses)
        self.agents = list(self.possible_agents)
        self._steps = 0
        pose = self.world.poses
        observations = {a: readings[i].astype(np.float32) for a, i in self._index.items()}
        infos = {a: {"pose": pose[i], "speeds": np.zeros(2)} for a, i in self._index.items()}
        return observations, infos

    def step(
        self, actions: dict[str, np.ndarray]
    ) -> tuple[
        dict[str, np.ndarray],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """Move every robot by its action for one dt (all decide, then move in index order)."""
        if not self.agents:
            raise EmbevoError("MultiMazeEnv: the episode is over (or never began); call reset()")
        missing = [a for a in self.agents if a not in actions]
        unknown = [a for a in actions if a not in self._index]
        if missing or unknown:
            raise EmbevoError(
                f"actions: expected one action for each of the {len(self.agents)} agents"
                f" robot_0..robot_{self.n_robots - 1}"
                + (f"; missing {', '.join(missing[:5])}" if missing else "")
                + (f"; unknown {', '.join(map(str, unknown[:5]))}" if unknown else "")
            )
        outputs = np.empty((self.n_robots, 2))
        for agent, i in self._index.items():
            action = np.asarray(actions[agent], dtype=np.float64)
            if action.shape != (2,):
                raise EmbevoError(f"actions[{agent!r}]: expected shape (2,), got {action.shape}")
            outputs[i] = action
        readings, speeds, rewards = self.world.step(outputs)
        self._steps += 1
        pose = self.world.poses
        done = self._steps >= self.max_steps
        observations = {a: readings[i].astype(np.float32) for a, i in self._index.items()}
        reward = {a: float(rewards[i]) for a, i in self._index.items()}
        terminations = dict.fromkeys(self.possible_agents, False)
        truncations = dict.fromkeys(self.possible_agents, done)
        infos = {a: {"pose": pose[i], "speeds": speeds[i]} for a, i in self._index.items()}
        if done:
            self.agents = []
        return observations, reward, terminations, truncations, infos

    def state(self) -> np.ndarray:
        """All robots' poses ``(n, 3)`` (x, y, heading), float32: a global view."""
        return self.world.poses.astype(np.float32)

    def render(self) -> np.ndarray | None:
        """``rgb_array``: an RGB ``uint8`` picture of the arena, the robots and their rays."""
        if self.render_mode is None:
            import gymnasium

            gymnasium.logger.warn("render() called without a render_mode")
            return None
        from embevo.sim.render import render_array

        return render_array(
            self.arena,
            size=self.render_size,
            robots=self.world.poses,
            rays=True,
            shared=True,
            robot=self.robot,
            poses=False,
        )
