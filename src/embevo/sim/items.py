"""The objects of an arena beside its walls: energy items and light sources (numpy side).

How the two arena formats write them, checked and laid out here (the kernels that step them
are in :mod:`embevo.sim.senses`). An arena holds

* ``items (I, 5)``: ``x, y, radius, energy, regrow`` per energy item: a disc that a robot
  eats when its body touches it (gaining ``energy``); it grows back ``regrow`` steps later
  (0: never);
* ``lights (L, 7)``: ``x, y, intensity, range, period, on, phase`` per light source: its
  brightness falls linearly from ``intensity`` at the lamp to 0 at ``range`` metres, walls
  and discs cast shadows; with ``period > 0`` it is on during the first ``on`` steps of each
  ``period`` steps, shifted by ``phase`` (on at step ``t`` when ``(t + phase) % period <
  on``), with ``period = 0`` always on.

TOML: ``[[items]]`` tables (or one ``[items]`` table) with ``radius``, ``energy``,
``regrow``, ``positions = [[x, y], ...]`` and/or ``random = N`` items laid uniformly over the
free space by their own ``seed``; ``[[lights]]`` tables with ``position = [x, y]``,
``intensity``, ``range``, ``period``, ``on``, ``phase``. ASCII: ``*`` an item and ``L`` a
light at a cell's centre, header keys ``item_radius``, ``item_energy``, ``item_regrow``,
``items`` (a random count), ``item_seed``, ``light_intensity``, ``light_range``,
``light_period``, ``light_on``, ``light_phase``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

ITEM_COLUMNS = ("x", "y", "radius", "energy", "regrow")
LIGHT_COLUMNS = ("x", "y", "intensity", "range", "period", "on", "phase")
ITEM_DEFAULTS = {"radius": 0.03, "energy": 1.0, "regrow": 0, "random": 0, "seed": 0}
LIGHT_DEFAULTS = {"intensity": 1.0, "range": 2.0, "period": 0, "on": 0, "phase": 0}
MAX_ITEMS = 100_000
MAX_LIGHTS = 64  # each light sensor tests every wall against every light: keep them few
MAX_STEPS = 10**9  # a regrow delay, a light's period, on time or phase, in steps
MAX_SIZE = 1e5  # metres, and the largest energy or intensity
_TRIES = 200  # random layout: candidates per item, at most

Error = Callable[[str, str], Exception]  # (key, what was expected) -> the error to raise


def no_items() -> np.ndarray:
    """An empty items array ``(0, 5)``."""
    return np.zeros((0, len(ITEM_COLUMNS)))


def no_lights() -> np.ndarray:
    """An empty lights array ``(0, 7)``."""
    return np.zeros((0, len(LIGHT_COLUMNS)))


def _number(value: Any, key: str, error: Error, *, positive: bool = False) -> float:
    """A finite number >= 0 (> 0 if ``positive``) of at most :data:`MAX_SIZE`."""
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < 0 or (positive and value == 0) or value > MAX_SIZE:
        least = "a positive number" if positive else "a number >= 0"
        raise error(key, f"expected {least} (at most {MAX_SIZE:g}), got {value!r}")
    return float(value)


def _steps(value: Any, key: str, error: Error) -> int:
    """A count of steps: an int from 0 to :data:`MAX_STEPS`."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_STEPS:
        raise error(key, f"expected a whole number of steps from 0 to {MAX_STEPS:g}, got {value!r}")
    return int(value)


def _point(value: Any, key: str, error: Error, arena: Any, radius: float) -> tuple[float, float]:
    """``[x, y]`` in the arena's free space for a disc of ``radius`` (a light: 0)."""
    if not (
        isinstance(value, list | tuple)
        and len(value) == 2
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        and all(math.isfinite(v) and abs(v) <= MAX_SIZE for v in value)
    ):
        raise error(key, f"expected a point [x, y] of two numbers, got {value!r}")
    x, y = float(value[0]), float(value[1])
    if not arena.free_mask(np.array([[x, y]]), radius)[0]:
        what = f"a disc of radius {radius:g} m" if radius > 0 else "a point"
        raise error(key, f"({x:g}, {y:g}) is not free space: expected {what} clear of every wall")
    return x, y


def random_layout(arena: Any, count: int, radius: float, seed: int) -> np.ndarray:
    """``count`` points ``(count, 2)`` uniform over the arena's free space for a disc of
    ``radius``, from their own generator (``seed``): the same arena file, the same layout.
    Raises ``ValueError`` when the free space is too scarce for them."""
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = arena.bounds
    points: list[np.ndarray] = [np.zeros((0, 2))]
    have = 0
    for _ in range(_TRIES):
        if have >= count:
            break
        batch = rng.uniform((xmin, ymin), (xmax, ymax), (2 * (count - have) + 8, 2))
        free = batch[arena.free_mask(batch, radius)][: count - have]
        points.append(free)
        have += len(free)
    if have < count:
        raise ValueError(f"found free space for only {have} of {count} items")
    return np.concatenate(points).reshape(-1, 2)


def _item_group(
    table: Any, key: str, error: Error, arena: Any, line_key: Callable[[str], str]
) -> np.ndarray:
    """The rows ``(m, 5)`` of one ``[[items]]`` table."""
    if not isinstance(table, dict):
        raise error(
            key,
            f"expected a table of radius, energy, regrow, positions, random, seed, got {table!r}",
        )
    known = (*ITEM_DEFAULTS, "positions")
    for name in table:
        if name not in known:
            raise error(f"{key}.{name}", f"unknown key (expected one of: {', '.join(known)})")
    get = {**ITEM_DEFAULTS, **table}
    radius = _number(get["radius"], line_key(f"{key}.radius"), error, positive=True)
    energy = _number(get["energy"], line_key(f"{key}.energy"), error)
    regrow = _steps(get["regrow"], line_key(f"{key}.regrow"), error)
    count = _steps(get["random"], line_key(f"{key}.random"), error)
    seed = _steps(get["seed"], line_key(f"{key}.seed"), error)
    positions = get.get("positions", [])
    if not isinstance(positions, list):
        raise error(
            line_key(f"{key}.positions"), f"expected a list of points [x, y], got {positions!r}"
        )
    if count + len(positions) > MAX_ITEMS:
        raise error(key, f"{count + len(positions):,} items, more than the limit {MAX_ITEMS:,}")
    points = [
        _point(p, line_key(f"{key}.positions[{k}]"), error, arena, radius)
        for k, p in enumerate(positions)
    ]
    laid = np.array(points, dtype=np.float64).reshape(-1, 2)
    if count:
        try:
            laid = np.concatenate([laid, random_layout(arena, count, radius, seed)])
        except ValueError as problem:
            raise error(
                line_key(f"{key}.random"), f"{problem}: expected fewer or smaller items"
            ) from None
    rows = np.empty((len(laid), 5))
    rows[:, :2] = laid
    rows[:, 2:] = (radius, energy, regrow)
    return rows


def toml_items(value: Any, error: Error, arena: Any, line_key: Callable[[str], str]) -> np.ndarray:
    """The ``items`` key of a TOML arena (a table or a list of tables) as ``(I, 5)``."""
    tables = [value] if isinstance(value, dict) else value
    if not isinstance(tables, list):
        raise error("items", f"expected [[items]] tables, got {value!r}")
    groups = [
        _item_group(table, f"items[{k}]" if len(tables) > 1 else "items", error, arena, line_key)
        for k, table in enumerate(tables)
    ]
    items = np.concatenate([no_items(), *groups])
    if len(items) > MAX_ITEMS:
        raise error("items", f"{len(items):,} items, more than the limit {MAX_ITEMS:,}")
    return np.ascontiguousarray(items)


def _light(
    table: Any, key: str, error: Error, arena: Any, line_key: Callable[[str], str]
) -> list[float]:
    """One ``[[lights]]`` table as a row of :data:`LIGHT_COLUMNS`."""
    if not isinstance(table, dict):
        raise error(
            key, f"expected a table of position, intensity, range, period, on, phase, got {table!r}"
        )
    known = ("position", *LIGHT_DEFAULTS)
    for name in table:
        if name not in known:
            raise error(f"{key}.{name}", f"unknown key (expected one of: {', '.join(known)})")
    if "position" not in table:
        raise error(key, "missing key 'position' (expected position = [x, y])")
    x, y = _point(table["position"], line_key(f"{key}.position"), error, arena, 0.0)
    get = {**LIGHT_DEFAULTS, **table}
    return light_row(x, y, get, lambda name: line_key(f"{key}.{name}"), error)


def light_row(
    x: float, y: float, get: dict, key: Callable[[str], str], error: Error
) -> list[float]:
    """A light's row from its settings ``get`` (intensity, range, period, on, phase)."""
    intensity = _number(get["intensity"], key("intensity"), error, positive=True)
    reach = _number(get["range"], key("range"), error, positive=True)
    period = _steps(get["period"], key("period"), error)
    on = _steps(get["on"], key("on"), error)
    phase = _steps(get["phase"], key("phase"), error)
    if period and on > period:
        raise error(key("on"), f"expected at most the period ({period} steps), got {on}")
    return [x, y, intensity, reach, period, on, phase]


def toml_lights(value: Any, error: Error, arena: Any, line_key: Callable[[str], str]) -> np.ndarray:
    """The ``lights`` key of a TOML arena (a list of tables) as ``(L, 7)``."""
    tables = [value] if isinstance(value, dict) else value
    if not isinstance(tables, list):
        raise error("lights", f"expected [[lights]] tables, got {value!r}")
    if len(tables) > MAX_LIGHTS:
        raise error("lights", f"{len(tables)} lights, more than the limit {MAX_LIGHTS}")
    rows = [
        _light(table, f"lights[{k}]" if len(tables) > 1 else "lights", error, arena, line_key)
        for k, table in enumerate(tables)
    ]
    return np.ascontiguousarray(np.array(rows, dtype=np.float64).reshape(-1, len(LIGHT_COLUMNS)))


def light_on(light: np.ndarray, step: int) -> bool:
    """Whether a light (a row of :data:`LIGHT_COLUMNS`) is on at step ``step`` (the twin
    of the kernels' test)."""
    period = int(light[4])
    return period == 0 or (step + int(light[6])) % period < int(light[5])
