"""The Gymnasium face of the simulator: ``embevo/Maze-v0``, one robot in an arena.

Observation: the sensor readings (float32 Box in [0, 1]); action: the robot's two outputs in
[-1, 1]; reward: the step's obstacle-avoidance fitness; never terminated, truncated after
``max_steps`` steps. Registered by ``import embevo.sim`` (or named ``"embevo.sim:embevo/Maze-v0"``,
which has Gymnasium import it), with a vector entry point, :class:`MazeVectorEnv`::

    env = gymnasium.make("embevo/Maze-v0", arena="maze", start="4", render_mode="rgb_array")
    envs = gymnasium.make_vec("embevo/Maze-v0", num_envs=1024, vectorization_mode="vector_entry_point")

``task``: what a step's reward scores (`embevo.sim.tasks`, docs/tasks.md): ``"avoid"`` (the
paper's obstacle avoidance, the default), ``"forage"``, ``"phototaxis"``, ``"explore"`` or
``"module:Class"``, as a config's ``task``; ``arena`` and ``robot`` left unset are the task's.
The world is laid anew by the task (eaten items grow back) at every reset.
``fitness``: with the task 'avoid', a user fitness in place of the paper's
(``"module:function"`` or a compiled function, see `embevo.sim.user_fitness`), whose
``start`` is the pose at the last reset and ``step`` the steps since then.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from embevo.errors import EmbevoError
from embevo.sim import DEFAULT_MAX_STEPS
from embevo.sim.arena import Arena, load_arena
from embevo.sim.robot import RobotSpec, get_robot


def _positive(label: str, value: Any) -> int:
    """``value`` as an int >= 1 (a clear error naming ``label`` otherwise)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise EmbevoError(f"{label}: expected a positive int, got {value!r}")
    return int(value)


def task_world(
    arena: Arena | str | None, robot: RobotSpec | str | None, task: Any
) -> tuple[Any, Arena, RobotSpec]:
    """The task (`embevo.sim.tasks`: a name, "module:Class" or a task object; None: 'avoid')
    with its arena and robot, or those given: what an env is made of."""
    from embevo.sim.tasks import get_task

    the_task = get_task(task)
    return (
        the_task,
        load_arena(the_task.arena if arena is None else arena),
        get_robot(the_task.robot if robot is None else robot),
    )


def _robots_in_copies(
    env: Any,
    n: int,
    arena: Arena | str | None,
    robot: RobotSpec | str | None,
    start: str,
    task: Any = None,
    **world: Any,
) -> spaces.Box:
    """Set ``env``'s task, arena, robot, start and world (``n`` robots, each in its own copy
    of the arena); return one robot's observation space (its readings)."""
    from embevo.sim.world import BatchWorld

    env.task, env.arena, env.robot = task_world(arena, robot, task)
    if start != "random":
        env.arena.pose(start)  # raises for an unknown pose name
    env.start = start
    env.world = BatchWorld(env.arena, env.robot, n, task=env.task, **world)
    shape = (env.world.readings.shape[1],)
    return spaces.Box(0.0, 1.0, shape=shape, dtype=np.float32)


class MazeEnv(gymnasium.Env):
    """One robot of ``robot`` in ``arena``, starting at a random free pose or a named one.

    ``start``: ``"random"`` (uniform over free space, from the env's seeded generator) or a
    pose name of the arena (e.g. ``"4"``); ``reset(options={"pose": name})`` overrides it for
    one episode. Noise streams are reseeded from the env's generator at every reset.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(
        self,
        arena: Arena | str | None = None,
        robot: RobotSpec | str | None = None,
        max_steps: int = DEFAULT_MAX_STEPS,
        start: str = "random",
        sensor_noise: float = 0.0,
        motor_noise: float = 0.0,
        fitness: Any = None,
        task: Any = None,
        render_mode: str | None = None,
        render_size: int = 400,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EmbevoError(
                f"render_mode: expected 'rgb_array', 'human' or None, got {render_mode!r}"
            )
        self.max_steps = _positive("max_steps", max_steps)
        self.render_mode = render_mode
        self.render_size = render_size
        noise = {"sensor_noise": sensor_noise, "motor_noise": motor_noise}
        self.observation_space = _robots_in_copies(
            self, 1, arena, robot, start, **noise, fitness=fitness, task=task
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._steps = 0
        self._path: list[np.ndarray] = []
        self._figure: Any = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Place the robot (random or named pose) and return its first observation."""
        super().reset(seed=seed)
        start = (options or {}).get("pose", self.start)
        if start == "random":
            pose = self.arena.random_free_pose(self.np_random, self.robot.radius)
        else:
            pose = self.arena.pose(start)
        self.world.seed_noise([int(self.np_random.integers(0, 2**63))])
        readings = self.world.reset([pose])
        self._steps = 0
        self._path = [self.world.poses[0]]
        return readings[0].astype(np.float32), {"pose": self.world.poses[0]}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply the two outputs for one dt; reward = the step's fitness (the paper's by default)."""
        outputs = np.asarray(action, dtype=np.float64).reshape(1, 2)
        readings, speeds, rewards = self.world.step(outputs)
        self._steps += 1
        pose = self.world.poses[0]
        self._path.append(pose)
        truncated = self._steps >= self.max_steps
        info = {"pose": pose, "speeds": speeds[0]}
        if self.render_mode == "human":
            self.render()
        return readings[0].astype(np.float32), float(rewards[0]), False, truncated, info

    def _picture(self) -> np.ndarray:
        from embevo.sim.render import render_array

        return render_array(
            self.arena,
            size=self.render_size,
            robots=self.world.poses,
            rays=True,
            trajectories=[np.array(self._path)],
            robot=self.robot,
            poses=False,
        )

    def render(self) -> np.ndarray | None:
        """``rgb_array``: an RGB array of the arena, robot, rays and path; ``human``: a window."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode")
            return None
        frame = self._picture()
        if self.render_mode == "rgb_array":
            return frame
        import matplotlib.pyplot as plt

        if self._figure is None:
            self._figure = plt.figure("embevo/Maze-v0")
            self._image = self._figure.add_subplot().imshow(frame)
            self._figure.axes[0].set_axis_off()
        else:
            self._image.set_data(frame)
        plt.pause(1.0 / self.metadata["render_fps"])
        return None

    def close(self) -> None:
        """Close the human-mode window, if any."""
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure)
            self._figure = None


class MazeVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`MazeEnv` stepped together: one robot per copy of the
    arena, all in one :class:`~embevo.sim.world.BatchWorld`, so a step is one kernel call.

    Made by ``gymnasium.make_vec("embevo/Maze-v0", num_envs=N,
    vectorization_mode="vector_entry_point", **kwargs)`` with :class:`MazeEnv`'s arguments
    (``render_mode`` None only). It gives what Gymnasium's ``SyncVectorEnv`` of ``N``
    :class:`MazeEnv` gives, bit for bit: the same seeding (``reset(seed=s)`` seeds copy
    ``i`` with ``s + i``, a list gives one seed per copy, None goes on with each copy's
    generator), the autoreset mode ``NEXT_STEP`` (the step after a copy's episode ended
    resets it: its observation is the new episode's first, reward 0), ``options["pose"]``
    and ``options["reset_mask"]`` (reset only those copies), the infos ``pose`` and
    ``speeds`` with their ``_pose`` and ``_speeds`` masks. An episode is truncated after
    ``min(max_steps, max_episode_steps)`` steps (``max_episode_steps``: the registration's
    time limit, 500). A user fitness's ``step`` counts the steps since the last reset of all
    copies at once (every copy's, unless some were reset alone).
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        arena: Arena | str | None = None,
        robot: RobotSpec | str | None = None,
        max_steps: int = DEFAULT_MAX_STEPS,
        start: str = "random",
        sensor_noise: float = 0.0,
        motor_noise: float = 0.0,
        fitness: Any = None,
        task: Any = None,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        self.num_envs = _positive("num_envs", num_envs)
        limit = _positive("max_steps", max_steps)
        if max_episode_steps is not None:
            limit = min(limit, _positive("max_episode_steps", max_episode_steps))
        if render_mode is not None:
            raise EmbevoError(
                f"render_mode: the vector env draws nothing (expected None, got {render_mode!r});"
                " MazeEnv draws one robot"
            )
        self.max_steps = limit
        self.render_mode = None
        noise = {"sensor_noise": sensor_noise, "motor_noise": motor_noise}
        self.single_observation_space = _robots_in_copies(
            self, self.num_envs, arena, robot, start, **noise, fitness=fitness, task=task
        )
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._generators: list[np.random.Generator | None] = [None] * self.num_envs
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self._ended = np.zeros(self.num_envs, dtype=np.bool_)  # reset at the next step
        self._reset_once = False

    def _seeds(self, seed: int | Sequence[int | None] | None) -> list[int | None]:
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            return [int(seed) + i for i in range(self.num_envs)]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise EmbevoError(
                f"seed: expected an int, None or a list of {self.num_envs} seeds, got {len(seeds)}"
            )
        return seeds

    def _place(self, robots: np.ndarray, seeds: Sequence[int | None], start: str) -> np.ndarray:
        """Each chosen copy's start pose and noise stream, drawn from its generator as
        :meth:`MazeEnv.reset` draws them; the world's robots placed there."""
        poses, noise = [], []
        for i, seed in zip(robots.tolist(), seeds, strict=True):
            if seed is not None or self._generators[i] is None:
                self._generators[i] = seeding.np_random(seed)[0]
            rng = self._generators[i]
            if start == "random":
                poses.append(self.arena.random_free_pose(rng, self.robot.radius))
            else:
                poses.append(self.arena.pose(start))
            noise.append(int(rng.integers(0, 2**63)))
        everyone = len(robots) == self.num_envs
        self.world.seed_noise(noise, None if everyone else robots)
        self._steps[robots] = 0
        self._ended[robots] = False
        if everyone:
            return self.world.reset(poses)
        return self.world.reset_robots(robots, poses)

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every copy (or those of ``options["reset_mask"]``); their first observations."""
        seeds = self._seeds(seed)
        if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            super().reset(seed=int(seed))
        options = options or {}
        mask = options.get("reset_mask")
        if mask is None:
            mask = np.ones(self.num_envs, dtype=np.bool_)
        else:
            mask = np.asarray(mask)
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_ or not mask.any():
                raise EmbevoError(
                    f"options['reset_mask']: expected {self.num_envs} bools, at least one True"
                )
            if not self._reset_once and not mask.all():
                raise EmbevoError("options['reset_mask']: the first reset resets every copy")
        robots = np.flatnonzero(mask)
        start = options.get("pose", self.start)
        readings = self._place(robots, [seeds[i] for i in robots], start)
        self._reset_once = True
        obs = self.world.readings.astype(np.float32)
        obs[robots] = readings
        pose = np.zeros((self.num_envs, 3))
        pose[robots] = self.world.poses[robots]
        return obs, {"pose": pose, "_pose": mask.copy()}

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Every copy moves by its action (one kernel call), except those whose episode ended
        at the last step: they start a new one (autoreset ``NEXT_STEP``)."""
        outputs = np.asarray(actions, dtype=np.float64)
        if outputs.shape != (self.num_envs, 2):
            raise EmbevoError(f"actions: expected shape ({self.num_envs}, 2), got {outputs.shape}")
        ended = np.flatnonzero(self._ended)
        if len(ended) == self.num_envs:  # all start anew: nothing moves
            readings = self._place(ended, [None] * len(ended), self.start)
            zeros = np.zeros(self.num_envs)
            rewards, speeds = zeros, np.zeros((self.num_envs, 2))
        else:
            readings, speeds, rewards = self.world.step(outputs)
            if len(ended):  # the step moved them too: their reset overwrites all of it
                readings[ended] = self._place(ended, [None] * len(ended), self.start)
                rewards[ended] = 0.0
                speeds[ended] = 0.0
        self._steps += 1
        self._steps[ended] = 0
        truncated = self._steps >= self.max_steps
        self._ended = truncated.copy()
        moved = np.ones(self.num_envs, dtype=np.bool_)
        moved[ended] = False
        infos = {"pose": self.world.poses, "_pose": np.ones(self.num_envs, dtype=np.bool_)}
        if moved.any():  # a copy just reset has no speeds (as in MazeEnv.reset's info)
            infos |= {"speeds": speeds, "_speeds": moved}
        terminated = np.zeros(self.num_envs, dtype=np.bool_)
        return readings.astype(np.float32), rewards, terminated, truncated, infos
