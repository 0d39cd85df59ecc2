"""embevo.sim: a fast batched 2D world of round wheeled robots with ray-cast distance sensors.

Arenas (:mod:`.arena`, their energy items and lights in :mod:`.items`), robot presets
(:mod:`.robot`), tasks (:mod:`.tasks`), the batched world (:mod:`.world`, on
the numba kernels of :mod:`.kernels`), the radio model and swarm placement (:mod:`.radio`), a
Gymnasium environment (``embevo/Maze-v0``, registered on import), a PettingZoo environment of
robots sharing one arena (:mod:`.pettingzoo_env`, imported on demand) and pictures
(:mod:`.render`). ``BatchWorld`` loads numba lazily, so that reading arenas stays quick.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from embevo.sim.arena import DEFAULT_ARENA, Arena, ArenaError, Pose, list_arenas, load_arena
from embevo.sim.radio import free_start_poses, neighbours
from embevo.sim.robot import PRESETS, RobotSpec, get_robot, list_robots
from embevo.sim.tasks import Task, get_task, list_tasks

if TYPE_CHECKING:
    from embevo.sim.world import BatchWorld

__all__ = [
    "DEFAULT_ARENA",
    "PRESETS",
    "Arena",
    "ArenaError",
    "BatchWorld",
    "Pose",
    "RobotSpec",
    "Task",
    "free_start_poses",
    "get_robot",
    "get_task",
    "list_arenas",
    "list_robots",
    "list_tasks",
    "load_arena",
    "neighbours",
]

GYM_ID = "embevo/Maze-v0"


def __getattr__(name: str) -> Any:
    """Import the numba-backed world only when it is first used."""
    if name == "BatchWorld":
        from embevo.sim.world import BatchWorld

        return BatchWorld
    raise AttributeError(f"module 'embevo.sim' has no attribute {name!r}")


def _register_gym() -> None:
    """Register ``embevo/Maze-v0`` with Gymnasium once (importing embevo.sim twice is
    harmless): the one-robot env, its vector entry point (all robots in one world) and the
    time limit of an episode (its ``max_steps``' default)."""
    try:
        import gymnasium
    except ImportError:  # pragma: no cover - gymnasium is a dependency
        return
    from embevo.sim.gym_env import DEFAULT_MAX_STEPS

    if GYM_ID not in gymnasium.registry:
        gymnasium.register(
            id=GYM_ID,
            entry_point="embevo.sim.gym_env:MazeEnv",
            vector_entry_point="embevo.sim.gym_env:MazeVectorEnv",
            max_episode_steps=DEFAULT_MAX_STEPS,
        )


_register_gym()
