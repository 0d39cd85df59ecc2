"""embevo.sim: a fast batched 2D world of round wheeled robots with ray-cast distance sensors.

Arenas (:mod:`.arena`, their energy items and lights in :mod:`.items`), robot presets
(:mod:`.robot`), tasks (:mod:`.tasks`), the batched world (:mod:`.world`, on
the numba kernels of :mod:`.kernels`), the radio model and swarm placement (:mod:`.radio`), a
Gymnasium environment (``embevo/Maze-v0``, registered on import), a PettingZoo environment of
robots sharing one arena (:mod:`.pettingzoo_env`, imported on demand) and pictures
(:mod:`.render`). ``BatchWorld`` loads numba lazily, so that reading arenas stays quick;
Gymnasium is not imported for the registration: the env is registered when Gymnasium is
(at once if it already is), so that a process that makes no env never loads it.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
from collections.abc import Sequence
from types import ModuleType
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
DEFAULT_MAX_STEPS = 500  # an episode's steps in the Gymnasium and PettingZoo envs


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
    if GYM_ID not in gymnasium.registry:
        gymnasium.register(
            id=GYM_ID,
            entry_point="embevo.sim.gym_env:MazeEnv",
            vector_entry_point="embevo.sim.gym_env:MazeVectorEnv",
            max_episode_steps=DEFAULT_MAX_STEPS,
        )


class _RegisterOnImport(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """An import hook, asked first for Gymnasium only: it finds it as Python would and lets
    its own loader run it whole; then it registers the env and leaves the import system as
    it was."""

    def __init__(self) -> None:
        self._loader: importlib.abc.Loader | None = None

    def find_spec(
        self, name: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if name != "gymnasium" or self._loader is not None:
            return None
        spec = importlib.machinery.PathFinder.find_spec(name, path)
        if spec is None or spec.loader is None:
            return None
        self._loader, spec.loader = spec.loader, self
        return spec

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return self._loader.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        try:
            self._loader.exec_module(module)
        finally:
            module.__spec__.loader = module.__loader__ = self._loader
        if self in sys.meta_path:
            sys.meta_path.remove(self)
        _register_gym()


def _register_when_gym_is_imported() -> None:
    if "gymnasium" in sys.modules:
        _register_gym()
    elif not any(type(f).__name__ == "_RegisterOnImport" for f in sys.meta_path):
        sys.meta_path.insert(0, _RegisterOnImport())


_register_when_gym_is_imported()
