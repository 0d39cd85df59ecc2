"""Compiled (numba) kernels of the world's objects: energy items, lights, energy, coverage.

:mod:`embevo.sim.kernels` calls these from the object variants of a robot's step only
(``kernels.OBJECTS``; a distance-only world's step is compiled without them), when its world
has any of them (``stepped``, ``extra``). They read the wide bundles of
:mod:`embevo.sim.kernels` (``GeometryObjects``, ``ModelObjects``, ``StateObjects``):

* ``Geometry``: ``items (I, 5)`` (``x, y, radius, energy, regrow``), their broad phase on
  the walls' grid (cell ``c`` lists the items ``item_idx[item_start[c]:item_start[c + 1]]``
  within sensing reach of it), ``lights (L, 7)`` (``x, y, intensity, range, period, on,
  phase``) and the coverage grid (``cov_inv_h``, ``cov_nx``, ``cov_ny`` from the arena's
  corner ``x0, y0``);
* ``Model``: the extra senses' columns in a row of readings and the energy model;
* ``State``: per robot its ``clock`` (steps since its reset), ``energy``, what it
  ``gained`` by eating in its last step, the ``light`` at its centre, whether its last step
  entered a ``fresh`` coverage cell, its ``visited`` cells; per arena copy (one per robot,
  or one for robots sharing an arena) ``item_back``: the clock at which each item is back
  (an item is there while ``clock >= item_back``).

The rules (docs/sim.md, "Objects, senses and energy"): at the end of its move a robot eats
the first item present (in index order) that its body touches, at most one per step; the
item is gone for ``regrow`` steps (0: for good), for every robot of its arena copy. Then it
gains the item's energy (up to the maximum) and pays ``cost_step + cost_speed * |v| /
v_max``, down to 0; a robot at 0 stops (its outputs count as 0) until it gains energy.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

NEVER = 2**62  # item_back of an item that never grows back
kernel = njit(cache=True, error_model="numpy")
# A robot-step's parts are inlined into the object variants of the step (numba IR): a call
# would hand over the wide bundles, some two hundred words, twice per robot-step.
inlined = njit(inline="always", cache=True, error_model="numpy")


@kernel
def cell_index(x: float, y: float, x0: float, y0: float, inv_h: float, nx: int, ny: int) -> int:
    """The cell of (x, y) in a grid of ``nx`` x ``ny`` cells from (x0, y0) (clamped)."""
    ix = int(math.floor((x - x0) * inv_h))
    iy = int(math.floor((y - y0) * inv_h))
    ix = 0 if ix < 0 else (nx - 1 if ix >= nx else ix)
    iy = 0 if iy < 0 else (ny - 1 if iy >= ny else iy)
    return iy * nx + ix


@inlined
def rays_circle(
    best: np.ndarray, i: int, base: int, x: float, y: float, ch: float, sh: float,
    ray_cos: np.ndarray, ray_sin: np.ndarray, cx: float, cy: float, r: float,
) -> None:  # fmt: skip
    """Shorten ``best[i, base + k]`` to the distance along each ray ``k`` to a circle's near
    side where the ray meets it (0 from inside); the rays in one vector, without branches."""
    mx = cx - x
    my = cy - y
    mm = mx * mx + my * my - r * r
    for k in range(ray_cos.shape[0]):
        dx = ch * ray_cos[k] - sh * ray_sin[k]
        dy = sh * ray_cos[k] + ch * ray_sin[k]
        b = mx * dx + my * dy
        disc = b * b - mm
        t = b - math.sqrt(disc if disc > 0.0 else 0.0)
        t = t if t > 0.0 else 0.0
        hit = (not disc < 0.0) & (not (b < 0.0) & (mm > 0.0)) & (t < best[i, base + k])
        best[i, base + k] = t if hit else best[i, base + k]


@kernel
def light_on(lights: np.ndarray, k: int, clock: int) -> bool:
    """Whether light ``k`` is on at step ``clock`` (see `embevo.sim.items.light_on`)."""
    period = int(lights[k, 4])
    return period == 0 or (clock + int(lights[k, 6])) % period < int(lights[k, 5])


@kernel
def shadowed(geo, px: float, py: float, lx: float, ly: float) -> bool:  # noqa: ANN001
    """Whether a wall or a disc lies across the segment from (px, py) to a light (lx, ly)."""
    segs = geo.segs
    dx = lx - px
    dy = ly - py
    for w in range(segs.shape[0]):
        ex = segs[w, 2]
        ey = segs[w, 3]
        den = dx * ey - dy * ex
        if den == 0.0:
            continue
        qx = segs[w, 0] - px
        qy = segs[w, 1] - py
        t = (qx * ey - qy * ex) / den  # along the light's segment
        u = (qx * dy - qy * dx) / den  # along the wall
        if t > 0.0 and t < 1.0 and u >= 0.0 and u <= 1.0:
            return True
    length2 = dx * dx + dy * dy
    circs = geo.circs
    for o in range(circs.shape[0]):
        cx = circs[o, 0] - px
        cy = circs[o, 1] - py
        u = (cx * dx + cy * dy) / length2 if length2 > 0.0 else 0.0
        u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
        if (u * dx - cx) ** 2 + (u * dy - cy) ** 2 < circs[o, 2] * circs[o, 2]:
            return True
    return False


@kernel
def brightness(geo, x: float, y: float, clock: int) -> float:  # noqa: ANN001
    """The light at (x, y) at step ``clock``: the sum over the lights on and in sight of
    ``intensity * (1 - distance / range)`` (0 beyond range), at most 1."""
    lights = geo.lights
    total = 0.0
    for k in range(lights.shape[0]):
        if not light_on(lights, k, clock):
            continue
        d = math.sqrt((lights[k, 0] - x) ** 2 + (lights[k, 1] - y) ** 2)
        reach = lights[k, 3]
        if d >= reach or shadowed(geo, x, y, lights[k, 0], lights[k, 1]):
            continue
        total += lights[k, 2] * (1.0 - d / reach)
    return total if total < 1.0 else 1.0


@inlined
def sense_extra(
    i: int,
    x: float,
    y: float,
    ch: float,
    sh: float,
    geo,
    model,
    state,
    copy: int,  # noqa: ANN001
) -> None:
    """Robot ``i``'s readings beyond its distance rays, while ``readings[i, :S]`` still
    hold the rays' hit distances (walls, discs, robots: they hide items): the item rays
    (the nearest item along each ray, read as the distance rays are; 1: none in sight),
    the light sensors, its energy level and its ground sensor; and the light at its centre.
    ``copy``: its arena copy's row of ``item_back``."""
    best = state.readings
    sensors = model.sensors
    n_rays = sensors.shape[0]
    radius = model.radius
    clock = state.clock[i]
    if model.item_rays:
        base = n_rays
        for k in range(n_rays):
            best[i, base + k] = best[i, k]
        if geo.items.shape[0] > 0:
            items = geo.items
            cell = cell_index(x, y, geo.x0, geo.y0, geo.inv_h, geo.nx, geo.ny)
            far = radius + sensors[0, 2]
            for k in range(1, n_rays):
                far = max(far, radius + sensors[k, 2])
            for q in range(geo.item_start[cell], geo.item_start[cell + 1]):
                j = geo.item_idx[q]
                reach = far + items[j, 2]  # an item out of every ray's reach is skipped once
                near = (items[j, 0] - x) ** 2 + (items[j, 1] - y) ** 2 <= reach * reach
                if near and clock >= state.item_back[copy, j]:
                    rays_circle(
                        best, i, base, x, y, ch, sh, model.ray_cos, model.ray_sin,
                        items[j, 0], items[j, 1], items[j, 2],
                    )  # fmt: skip
        for k in range(n_rays):  # an item beyond the ray's first hit is hidden: 1
            value = (best[i, base + k] - radius) / sensors[k, 2]
            value = value if best[i, base + k] < best[i, k] else 1.0
            best[i, base + k] = 0.0 if value < 0.0 else (1.0 if value > 1.0 else value)
    if geo.lights.shape[0] > 0:
        state.light[i] = brightness(geo, x, y, clock)
    for s in range(model.light_cos.shape[0]):
        lc = model.light_cos[s]
        ls = model.light_sin[s]
        px = x + radius * (ch * lc - sh * ls)
        py = y + radius * (sh * lc + ch * ls)
        best[i, model.light_col + s] = brightness(geo, px, py, clock)
    if model.energy_col >= 0:
        best[i, model.energy_col] = state.energy[i] / model.e_max
    if model.ground_col >= 0:
        best[i, model.ground_col] = 1.0 - state.fresh[i]


@inlined
def after_move(i: int, geo, model, state, copy: int) -> None:  # noqa: ANN001
    """What robot ``i``'s move did to the world and to it: its clock goes on, it eats the
    first item present that its body touches (gone for its ``regrow`` steps), its energy
    gains and pays, its coverage cell is marked (``fresh`` if new in this evaluation)."""
    clock = state.clock[i] + 1
    state.clock[i] = clock
    x = state.pos[i, 0]
    y = state.pos[i, 1]
    gain = 0.0
    if geo.items.shape[0] > 0:
        items = geo.items
        cell = cell_index(x, y, geo.x0, geo.y0, geo.inv_h, geo.nx, geo.ny)
        for q in range(geo.item_start[cell], geo.item_start[cell + 1]):
            j = geo.item_idx[q]
            if clock < state.item_back[copy, j]:
                continue
            reach = model.radius + items[j, 2]
            if (items[j, 0] - x) ** 2 + (items[j, 1] - y) ** 2 < reach * reach:
                gain = items[j, 3]
                regrow = int(items[j, 4])
                state.item_back[copy, j] = clock + regrow if regrow > 0 else NEVER
                break
    state.gained[i] = gain
    if model.energy_on:
        energy = state.energy[i] + gain
        energy = model.e_max if energy > model.e_max else energy
        energy -= model.cost_step + model.cost_speed * state.speeds[i, 0]
        state.energy[i] = 0.0 if energy < 0.0 else energy
    if state.visited.shape[1] > 0:
        c = cell_index(x, y, geo.x0, geo.y0, geo.cov_inv_h, geo.cov_nx, geo.cov_ny)
        state.fresh[i] = 1.0 if state.visited[i, c] == 0 else 0.0
        state.visited[i, c] = 1


@kernel
def begin_coverage(lo: int, hi: int, geo, state) -> None:  # noqa: ANN001
    """An evaluation begins for robots ``lo`` to ``hi - 1``: their coverage is cleared and
    the cell each stands on marked as visited (it is not new)."""
    for i in range(lo, hi):
        state.fresh[i] = 0.0
        if state.visited.shape[1] == 0:
            continue
        for c in range(state.visited.shape[1]):
            state.visited[i, c] = 0
        c = cell_index(
            state.pos[i, 0], state.pos[i, 1], geo.x0, geo.y0, geo.cov_inv_h, geo.cov_nx,
            geo.cov_ny,
        )  # fmt: skip
        state.visited[i, c] = 1


# -- the built-in tasks' rewards (embevo.sim.tasks): reward(state, i, step) -> float --------


@kernel
def forage_reward(state, i: int, step: int) -> float:  # noqa: ANN001, ARG001
    """The energy robot ``i`` gathered in its step (the energy of the item it ate, or 0)."""
    return state.gained[i]


@kernel
def phototaxis_reward(state, i: int, step: int) -> float:  # noqa: ANN001, ARG001
    """The light at robot ``i``'s centre after its step, in [0, 1]."""
    return state.light[i]


@kernel
def explore_reward(state, i: int, step: int) -> float:  # noqa: ANN001, ARG001
    """1 if robot ``i``'s step entered a coverage cell new in this evaluation, else 0."""
    return state.fresh[i]
