"""Tasks: what a robot is scored on, with the arena, robot and world objects it needs.

A task names its reward (a compiled ``reward(state, i, step) -> float``, the slot drivers'
reward hook of :mod:`embevo.sim.kernels`), its default arena and robot preset, the extra
senses the world must compute for it, its energy model (or none) and the range of a slot's
fitness. The built-in tasks (:data:`TASKS`):

* ``avoid`` (the default): the paper's obstacle avoidance, ``V_t (1 - V_r) i`` per step,
  in the maze;
* ``forage``: the energy gathered from the arena's energy items, with an energy model;
* ``phototaxis``: the light reached, the brightness at the robot's centre per step;
* ``explore``: the new cells of a coverage grid the robot enters per step.

``get_task("forage")`` gives a built-in; ``get_task("module:Class")`` builds a user's class
(loaded through :func:`embevo.plugins.import_object`), which follows
:class:`embevo.contract.TaskLike` (subclassing :class:`Task` is the easy way). The numba rewards are imported only when a
task's ``reward`` is first read, so that naming tasks stays quick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from embevo.errors import EmbevoError

if TYPE_CHECKING:
    from embevo.sim.world import BatchWorld

DEFAULT_TASK = "avoid"
# What a task may ask the world to compute beyond the distance rays (its `senses`).
SENSES = ("items", "light", "energy", "coverage")
COVERAGE_CELL = 0.1  # metres: the side of a coverage grid's cell (explore, ground sensor)


@dataclass(frozen=True)
class EnergyModel:
    """A robot's energy: it starts at ``initial``, never exceeds ``maximum``, pays
    ``cost_step`` every step plus ``cost_speed`` times its normalised translational speed
    (``|v| / v_max`` of the move made), and gains an item's energy when it eats it. A robot
    at zero energy stops (its outputs count as 0) until it gains energy again."""

    initial: float = 1.0
    maximum: float = 1.0
    cost_step: float = 0.001
    cost_speed: float = 0.002

    def __post_init__(self) -> None:
        for label in ("initial", "maximum", "cost_step", "cost_speed"):
            value = getattr(self, label)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise EmbevoError(f"energy model: {label}: expected a number, got {value!r}")
            if not (math.isfinite(value) and value >= 0):
                raise EmbevoError(f"energy model: {label}: expected a number >= 0, got {value!r}")
        if not self.maximum > 0:
            raise EmbevoError(f"energy model: maximum: expected > 0, got {self.maximum!r}")
        if self.initial > self.maximum:
            raise EmbevoError(
                f"energy model: initial: expected at most maximum = {self.maximum!r},"
                f" got {self.initial!r}"
            )


class Task:
    """A task: its reward and what it needs. Subclass it (or give the same attributes) for a
    task of your own, ``task = "module:Class"`` (built with no arguments).

    - ``name``, ``description``: for listings and reports;
    - ``reward``: a numba function ``reward(state, i, step) -> float``: robot ``i``'s reward
      for scored step ``step`` (0 first) of a slot, read from ``state`` (the
      :class:`embevo.sim.kernels.State` bundle) after the robot moved and sensed;
    - ``arena``, ``robot``: its default arena name and robot preset;
    - ``fitness_name``: one line naming a slot's fitness (the sum of the rewards);
    - ``fitness_range(evaluation_steps) -> (lo, hi)``: the range of a slot's fitness;
    - ``senses``: what the world must compute beyond the distance rays, from :data:`SENSES`;
    - ``energy``: an :class:`EnergyModel` or None (robots never run out);
    - ``reset(world, robots)``: what a new evaluation or validation start re-lays (by
      default every eaten item of those robots' arena copies grows back).
    """

    name: str = ""
    description: str = ""
    arena: str = "maze"
    robot: str = "paper-sim"
    fitness_name: str = ""
    senses: tuple[str, ...] = ()
    energy: EnergyModel | None = None
    coverage_cell: float = COVERAGE_CELL

    @property
    def reward(self) -> Any:
        """The compiled reward hook ``reward(state, i, step) -> float``."""
        raise NotImplementedError

    def fitness_range(self, evaluation_steps: int) -> tuple[float, float]:
        """The range ``(lo, hi)`` of a slot's fitness over ``evaluation_steps`` steps."""
        return 0.0, float(evaluation_steps)

    def reset(self, world: BatchWorld, robots: Any = None) -> None:
        """Re-lay the world's objects for a new start of ``robots`` (None: all): every eaten
        item grows back (robots in a shared arena share one set of items)."""
        world.restore_items(robots)

    def __repr__(self) -> str:
        return f"<task {self.name!r}>"


class Avoid(Task):
    """The paper's obstacle avoidance in the maze (today's task, the default)."""

    name = "avoid"
    description = (
        "Obstacle avoidance (the paper's fitness): move fast, straight and away from walls."
    )
    arena = "maze"
    robot = "paper-sim"
    fitness_name = "obstacle avoidance: the sum of V_t (1 - V_r) i over the evaluation steps"

    @property
    def reward(self) -> Any:
        from embevo.sim import kernels

        return kernels.obstacle_avoidance


class Forage(Task):
    """Foraging: find and eat the arena's energy items; a robot at zero energy stops."""

    name = "forage"
    description = (
        "Foraging (roborobo's and mEDEA's setting): eat energy items to gather energy;"
        " moving costs energy and a robot at zero energy stops."
    )
    arena = "forage"
    robot = "paper-sim-forage"
    fitness_name = "energy gathered: the energy of the items eaten over the evaluation steps"
    senses = ("items", "energy")
    energy = EnergyModel()
    max_gain = 0.25  # the energy of the forage arena's items: a step eats one item at most

    @property
    def reward(self) -> Any:
        from embevo.sim import senses

        return senses.forage_reward

    def fitness_range(self, evaluation_steps: int) -> tuple[float, float]:
        """From 0 to one item of :attr:`max_gain` eaten every step."""
        return 0.0, float(evaluation_steps) * self.max_gain


class Phototaxis(Task):
    """Phototaxis: reach the light (walls cast shadows, lamps may go on and off)."""

    name = "phototaxis"
    description = "Phototaxis: get to where the light is brightest (walls cast shadows)."
    arena = "lights"
    robot = "paper-sim-light"
    fitness_name = (
        "light reached: the brightness at the robot's centre (0-1) summed over the evaluation steps"
    )
    senses = ("light",)

    @property
    def reward(self) -> Any:
        from embevo.sim import senses

        return senses.phototaxis_reward


class Explore(Task):
    """Exploration: cover as many cells of the arena as possible in each evaluation."""

    name = "explore"
    description = (
        f"Exploration: enter as many new {COVERAGE_CELL:g} m cells of the arena as possible"
        " in each evaluation."
    )
    arena = "rooms"
    robot = "paper-sim-explore"
    fitness_name = (
        f"new cells covered: the {COVERAGE_CELL:g} m cells entered for the first time in the"
        " evaluation"
    )
    senses = ("coverage",)

    @property
    def reward(self) -> Any:
        from embevo.sim import senses

        return senses.explore_reward


TASKS: dict[str, type[Task]] = {
    "avoid": Avoid, "forage": Forage, "phototaxis": Phototaxis, "explore": Explore
}  # fmt: skip


def list_tasks() -> list[str]:
    """The built-in task names, in a fixed order."""
    return list(TASKS)


def get_task(name: str | Task | None = None) -> Task:
    """A task: a built-in by name (:func:`list_tasks`), ``"module:Class"`` (a user's class,
    built with no arguments), or a task object (returned as it is). None: the default."""
    if name is None:
        name = DEFAULT_TASK
    if not isinstance(name, str):
        if callable(getattr(name, "fitness_range", None)) and hasattr(name, "reward"):
            return name
        raise EmbevoError(f"task: expected a name or a Task, got {name!r}")
    if name in TASKS:
        return TASKS[name]()
    if ":" not in name:
        raise EmbevoError(
            f"unknown task {name!r} (expected one of: {', '.join(TASKS)}; or 'module:Class')"
        )
    from embevo.plugins import import_object

    cls = import_object(name, f"task {name!r}", "a built-in name or 'module:Class'")
    if cls is None:
        module, _, attribute = name.partition(":")
        raise EmbevoError(f"task {name!r}: module {module!r} has no class {attribute!r}")
    try:
        task = cls() if isinstance(cls, type) else cls
    except Exception as error:  # the user's constructor: say what it raised
        raise EmbevoError(
            f"task {name!r}: building it with no arguments raised {type(error).__name__}: {error}"
        ) from None
    return task
