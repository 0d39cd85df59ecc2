"""The Gymnasium face of the simulator: ``embevo/Maze-v0``, one robot in an arena.

Observation: the sensor readings (float32 Box in [0, 1]); action: the robot's two outputs in
[-1, 1]; reward: the step's obstacle-avoidance fitness; never terminated, truncated after
``max_steps`` steps. Registered by ``import embevo.sim``::

    env = gymnasium.make("embevo/Maze-v0", arena="maze", start="4", render_mode="rgb_array")

``fitness``: the reward of a step, the paper's by default, or a user fitness
(``"module:function"`` or a compiled function, see `embevo.sim.user_fitness`), whose
``start`` is the pose at the last reset and ``step`` the steps since then.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from embevo.errors import EmbevoError
from embevo.sim.arena import DEFAULT_ARENA, Arena, load_arena
from embevo.sim.robot import DEFAULT_ROBOT, RobotSpec, get_robot

DEFAULT_MAX_STEPS = 500


class MazeEnv(gymnasium.Env):
    """One robot of ``robot`` in ``arena``, starting at a random free pose or a named one.

    ``start``: ``"random"`` (uniform over free space, from the env's seeded generator) or a
    pose name of the arena (e.g. ``"4"``); ``reset(options={"pose": name})`` overrides it for
    one episode. Noise streams are reseeded from the env's generator at every reset.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(
        self,
        arena: Arena | str = DEFAULT_ARENA,
        robot: RobotSpec | str = DEFAULT_ROBOT,
        max_steps: int = DEFAULT_MAX_STEPS,
        start: str = "random",
        sensor_noise: float = 0.0,
        motor_noise: float = 0.0,
        fitness: Any = None,
        render_mode: str | None = None,
        render_size: int = 400,
    ) -> None:
        from embevo.sim.world import BatchWorld

        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EmbevoError(
                f"render_mode: expected 'rgb_array', 'human' or None, got {render_mode!r}"
            )
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
            raise EmbevoError(f"max_steps: expected a positive int, got {max_steps!r}")
        self.arena = load_arena(arena)
        self.robot = get_robot(robot)
        if start != "random":
            self.arena.pose(start)  # raises for an unknown pose name
        self.start = start
        self.max_steps = max_steps
        self.render_mode = render_mode
        self.render_size = render_size
        self.world = BatchWorld(
            self.arena,
            self.robot,
            1,
            sensor_noise=sensor_noise,
            motor_noise=motor_noise,
            fitness=fitness,
        )
        n = self.robot.n_sensors
        self.observation_space = spaces.Box(0.0, 1.0, shape=(n,), dtype=np.float32)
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
