"""Radio and placement for robots sharing one arena (issue 6: several robots, island model, mEDEA).

* :func:`neighbours`: who hears whom. A robot hears every other robot whose centre is within
  ``radio_range`` metres of its own. Radio goes through walls and obstacles (nothing blocks
  it): a disc model, the one the island model and mEDEA papers use, and cheap enough to ask
  every step (one ``(n, n)`` numpy distance matrix; about 20 us for 50 robots).
* :func:`free_start_poses`: ``n`` random start poses in free space that do not overlap each
  other, for :meth:`BatchWorld.reset` with ``shared=True``.
"""

from __future__ import annotations

import math

import numpy as np

from embevo.errors import EmbevoError
from embevo.sim.arena import Arena, ArenaError, load_arena

PLACEMENT_BATCH = 256  # candidate positions drawn (and checked against the walls) at once
PLACEMENT_MAX_CANDIDATES = 200_000  # the bound on tries before free_start_poses gives up


def neighbours(poses: np.ndarray, radio_range: float) -> np.ndarray:
    """``(n, n)`` bool: ``[i, j]`` is True where robot ``j`` hears robot ``i``.

    ``j`` hears ``i`` when ``i != j`` and the distance between their centres is at most
    ``radio_range`` metres (so the matrix is symmetric, with a False diagonal). No wall or
    obstacle blocks radio: only the distance counts. ``poses``: ``(n, 3)`` x, y, heading (or
    ``(n, 2)`` x, y), as :attr:`BatchWorld.poses` gives them.
    """
    array = np.asarray(poses, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] not in (2, 3):
        raise EmbevoError(
            f"poses: expected an (n, 3) array of x, y, heading, got shape {array.shape}"
        )
    if isinstance(radio_range, bool) or not (
        isinstance(radio_range, int | float | np.integer | np.floating)
        and math.isfinite(radio_range)
        and radio_range >= 0
    ):
        raise EmbevoError(
            f"radio_range: expected a finite number of metres >= 0, got {radio_range!r}"
        )
    x, y = array[:, 0], array[:, 1]
    hears = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :]) <= float(radio_range)
    np.fill_diagonal(hears, False)
    return hears


def free_start_poses(
    arena: Arena | str,
    n: int,
    rng: np.random.Generator,
    radius: float,
    min_separation: float | None = None,
) -> np.ndarray:
    """``n`` random poses ``(n, 3)`` (x, y, heading in radians) in free space, none overlapping.

    Each position is uniform over the arena's free space for a disc of ``radius``, and every
    two centres are at least ``min_separation`` metres apart (default ``2 * radius``: robots
    may touch but never overlap; it may not be less than that). Candidates are drawn in
    batches and kept greedily; after :data:`PLACEMENT_MAX_CANDIDATES` candidates without
    placing all ``n`` robots it raises :class:`ArenaError` naming the arena.
    """
    the_arena = load_arena(arena)
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise EmbevoError(f"n: expected a positive int (the number of robots), got {n!r}")
    if not (math.isfinite(radius) and radius > 0):
        raise EmbevoError(f"radius: expected a finite number of metres > 0, got {radius!r}")
    separation = 2.0 * radius if min_separation is None else float(min_separation)
    if not (math.isfinite(separation) and separation >= 2.0 * radius):
        raise EmbevoError(
            f"min_separation: expected at least 2 * radius = {2 * radius:g} m (robots must not"
            f" overlap), got {min_separation!r}"
        )
    n = int(n)
    xmin, ymin, xmax, ymax = the_arena.bounds
    placed = np.empty((n, 3))
    count = 0
    tried = 0
    min_sq = separation * separation
    while count < n and tried < PLACEMENT_MAX_CANDIDATES:
        xy = np.column_stack(
            [rng.uniform(xmin, xmax, PLACEMENT_BATCH), rng.uniform(ymin, ymax, PLACEMENT_BATCH)]
        )
        headings = rng.uniform(-math.pi, math.pi, PLACEMENT_BATCH)
        tried += PLACEMENT_BATCH
        free = the_arena.free_mask(xy, radius)
        for k in np.flatnonzero(free):
            d = placed[:count, :2] - xy[k]
            if count and np.min(d[:, 0] ** 2 + d[:, 1] ** 2) < min_sq:
                continue
            placed[count] = (xy[k, 0], xy[k, 1], headings[k])
            count += 1
            if count == n:
                break
    if count < n:
        raise ArenaError(
            f"arena {the_arena.name!r}: placed only {count} of {n} robots of radius {radius:g} m"
            f" at least {separation:g} m apart after {tried} random tries (expected room for all:"
            " use fewer robots, a smaller min_separation or a larger arena)"
        )
    return placed
