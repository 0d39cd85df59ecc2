"""Compiled (numba) kernels: perceptron, ray-cast sensors, swept-circle motion, fitness.

Everything a step does for one robot lives in the ``@njit`` functions below, and both the
per-step driver (:func:`step_batch`) and the whole-slot drivers (:func:`slot_independent`,
:func:`slot_independent_parallel`, :func:`slot_shared`) call the same ones, so that the two
paths give bit-identical results. ``cache=True`` keeps the machine code on disk.

Data layout (built by :mod:`embevo.sim.world`):

* ``segs`` ``(W, 7)``: wall segments ``ax, ay, ex, ey, nx, ny, length`` (start point,
  direction ``B - A``, unit normal, length).
* ``circs`` ``(K, 3)``: round obstacles ``x, y, r``.
* broad phase: a uniform grid of cells; cell ``c`` lists the walls ``seg_idx[seg_start[c]:
  seg_start[c + 1]]`` and obstacles ``circ_idx[circ_start[c]:circ_start[c + 1]]`` that lie
  within sensing or moving reach of any point of the cell.
* ``sensors`` ``(S, 3)``: ``cos(angle), sin(angle), range``.
* ``params``: the float parameters indexed by the ``P_*`` constants.
* ``rng`` ``(n,)`` uint64: one splitmix64 noise stream per robot.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

P_RADIUS = 0
P_VMAX = 1
P_WMAX = 2
P_DT = 3
P_WHEELS = 4  # 1.0 for the wheel drive, 0.0 for v-w
P_AXLE = 5
P_SENSOR_NOISE = 6
P_MOTOR_NOISE = 7
P_GRID_X0 = 8
P_GRID_Y0 = 9
P_GRID_INV_H = 10
P_GRID_NX = 11
P_GRID_NY = 12
P_SKIN = 13
P_SHARED = 14  # 1.0 when robots share the arena (see and hit each other)
P_HASH = 15  # 1.0 when shared robots are found through the spatial hash (many robots)
N_PARAMS = 16

SKIN = 1e-7  # metres: the gap a stopped robot keeps from what it touched
_NO_HIT = 2.0  # a sweep fraction meaning "no contact within this move"

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_TWO_PI = 2.0 * math.pi


# ---------------------------------------------------------------------------------------------
# Noise: splitmix64 per robot, Box-Muller normals


@njit(cache=True)
def _next_u64(rng: np.ndarray, i: int) -> np.uint64:
    z = rng[i] + _GOLDEN
    rng[i] = z
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@njit(cache=True)
def _uniform(rng: np.ndarray, i: int) -> float:
    """A float in (0, 1]: never 0, so that Box-Muller's log is finite."""
    return (float(_next_u64(rng, i) >> _S11) + 1.0) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def normal(rng: np.ndarray, i: int) -> float:
    """A standard normal draw from robot ``i``'s stream (one Box-Muller pair, cosine half)."""
    u1 = _uniform(rng, i)
    u2 = _uniform(rng, i)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(_TWO_PI * u2)


# ---------------------------------------------------------------------------------------------
# Controller and fitness (twins of embevo.core.controller.Perceptron and core.fitness)


@njit(cache=True)
def perceptron(genome: np.ndarray, readings: np.ndarray, n_sensors: int, out: np.ndarray) -> None:
    """``out[o] = tanh(sum_k genome[o*(S+1)+k] * readings[k] + genome[o*(S+1)+S])``."""
    base = 0
    for o in range(out.shape[0]):
        total = 0.0
        for k in range(n_sensors):
            total += genome[base + k] * readings[k]
        total += genome[base + n_sensors]
        out[o] = math.tanh(total)
        base += n_sensors + 1


@njit(cache=True)
def _unit(x: float) -> float:
    x = -x if x < 0.0 else x
    return 1.0 if x > 1.0 else x


@njit(cache=True)
def fitness(translational: float, rotational: float, readings: np.ndarray) -> float:
    """``V_t * (1 - V_r) * i`` with ``i`` the smallest reading, as in core.fitness."""
    nearest = 1.0
    for k in range(readings.shape[0]):
        if readings[k] < nearest:
            nearest = readings[k]
    if nearest < 0.0:
        nearest = 0.0
    return _unit(translational) * (1.0 - _unit(rotational)) * nearest


# ---------------------------------------------------------------------------------------------
# Shared arenas: a per-step spatial hash of robots on the walls' grid


@njit(cache=True)
def hash_robots(
    pos: np.ndarray, params: np.ndarray, rstart: np.ndarray, ritems: np.ndarray
) -> None:
    """Sort robots by grid cell: cell ``c`` holds ``ritems[rstart[c]:rstart[c + 1]]``."""
    n_cells = rstart.shape[0] - 1
    rstart[:] = 0
    for i in range(pos.shape[0]):
        rstart[_cell(pos[i, 0], pos[i, 1], params) + 1] += 1
    for c in range(n_cells):
        rstart[c + 1] += rstart[c]
    fill = rstart[:-1].copy()
    for i in range(pos.shape[0]):
        c = _cell(pos[i, 0], pos[i, 1], params)
        ritems[fill[c]] = i
        fill[c] += 1


@njit(cache=True)
def near_robots(
    i: int,
    x: float,
    y: float,
    reach: float,
    pos: np.ndarray,
    params: np.ndarray,
    rstart: np.ndarray,
    ritems: np.ndarray,
    near: np.ndarray,
) -> int:
    """Fill ``near`` with the other robots within ``reach`` of (x, y); return how many.

    With the hash (``P_HASH``), only robots hashed in the cells around (x, y) are looked at;
    without it (few robots), all of them.
    """
    reach2 = reach * reach
    m = 0
    if params[P_HASH] == 0.0:
        for j in range(pos.shape[0]):
            if j != i and (pos[j, 0] - x) ** 2 + (pos[j, 1] - y) ** 2 <= reach2:
                near[m] = j
                m += 1
        return m
    nx = int(params[P_GRID_NX])
    ny = int(params[P_GRID_NY])
    inv_h = params[P_GRID_INV_H]
    x0 = params[P_GRID_X0]
    y0 = params[P_GRID_Y0]
    ix0 = max(0, int(math.floor((x - reach - x0) * inv_h)))
    ix1 = min(nx - 1, int(math.floor((x + reach - x0) * inv_h)))
    iy0 = max(0, int(math.floor((y - reach - y0) * inv_h)))
    iy1 = min(ny - 1, int(math.floor((y + reach - y0) * inv_h)))
    for iy in range(iy0, iy1 + 1):
        for ix in range(ix0, ix1 + 1):
            c = iy * nx + ix
            for k in range(rstart[c], rstart[c + 1]):
                j = ritems[k]
                if j != i and (pos[j, 0] - x) ** 2 + (pos[j, 1] - y) ** 2 <= reach2:
                    near[m] = j
                    m += 1
    return m


# ---------------------------------------------------------------------------------------------
# Sensors


@njit(cache=True)
def _cell(x: float, y: float, params: np.ndarray) -> int:
    nx = int(params[P_GRID_NX])
    ny = int(params[P_GRID_NY])
    inv_h = params[P_GRID_INV_H]
    ix = int(math.floor((x - params[P_GRID_X0]) * inv_h))
    iy = int(math.floor((y - params[P_GRID_Y0]) * inv_h))
    ix = 0 if ix < 0 else (nx - 1 if ix >= nx else ix)
    iy = 0 if iy < 0 else (ny - 1 if iy >= ny else iy)
    return iy * nx + ix


@njit(cache=True)
def _ray_circle(x: float, y: float, dx: float, dy: float, cx: float, cy: float, r: float) -> float:
    """Distance along the unit ray to a circle's near side, or -1 when it misses."""
    mx = cx - x
    my = cy - y
    b = mx * dx + my * dy
    c = mx * mx + my * my - r * r
    disc = b * b - c
    if disc < 0.0 or b < 0.0 and c > 0.0:
        return -1.0
    t = b - math.sqrt(disc)
    return t if t > 0.0 else 0.0


@njit(cache=True)
def sense_one(
    i: int,
    pos: np.ndarray,
    readings: np.ndarray,
    rng: np.ndarray,
    segs: np.ndarray,
    circs: np.ndarray,
    seg_start: np.ndarray,
    seg_idx: np.ndarray,
    circ_start: np.ndarray,
    circ_idx: np.ndarray,
    rstart: np.ndarray,
    ritems: np.ndarray,
    near: np.ndarray,
    sensors: np.ndarray,
    params: np.ndarray,
) -> None:
    """Robot ``i``'s readings at its pose: rays vs walls, obstacles and (shared) other robots."""
    radius = params[P_RADIUS]
    x = pos[i, 0]
    y = pos[i, 1]
    ch = math.cos(pos[i, 2])
    sh = math.sin(pos[i, 2])
    cell = _cell(x, y, params)
    s0 = seg_start[cell]
    s1 = seg_start[cell + 1]
    c0 = circ_start[cell]
    c1 = circ_start[cell + 1]
    shared = params[P_SHARED] != 0.0
    noise = params[P_SENSOR_NOISE]
    n_sensors = sensors.shape[0]
    best = readings[i]  # used as scratch: the nearest hit distance of each ray so far
    far = 0.0
    for k in range(n_sensors):
        best[k] = radius + sensors[k, 2]
        if best[k] > far:
            far = best[k]
    for j in range(s0, s1):  # walls outside, rays inside: a far wall is skipped once
        w = seg_idx[j]
        qx = segs[w, 0] - x
        qy = segs[w, 1] - y
        ex = segs[w, 2]
        ey = segs[w, 3]
        line = qx * segs[w, 4] + qy * segs[w, 5]
        if line >= far or line <= -far:
            continue
        for k in range(n_sensors):
            dx = ch * sensors[k, 0] - sh * sensors[k, 1]
            dy = sh * sensors[k, 0] + ch * sensors[k, 1]
            den = dx * ey - dy * ex
            if den == 0.0:
                continue
            t = (qx * ey - qy * ex) / den
            if t < 0.0 or t >= best[k]:
                continue
            u = (qx * dy - qy * dx) / den
            if u >= 0.0 and u <= 1.0:
                best[k] = t
    m = near_robots(i, x, y, far + radius, pos, params, rstart, ritems, near) if shared else 0
    for k in range(n_sensors):
        dx = ch * sensors[k, 0] - sh * sensors[k, 1]
        dy = sh * sensors[k, 0] + ch * sensors[k, 1]
        for j in range(c0, c1):
            o = circ_idx[j]
            t = _ray_circle(x, y, dx, dy, circs[o, 0], circs[o, 1], circs[o, 2])
            if t >= 0.0 and t < best[k]:
                best[k] = t
        for q in range(m):
            j = near[q]
            t = _ray_circle(x, y, dx, dy, pos[j, 0], pos[j, 1], radius)
            if t >= 0.0 and t < best[k]:
                best[k] = t
    for k in range(n_sensors):
        value = (best[k] - radius) / sensors[k, 2]
        if noise > 0.0:
            value += noise * normal(rng, i)
        readings[i, k] = 0.0 if value < 0.0 else (1.0 if value > 1.0 else value)


# ---------------------------------------------------------------------------------------------
# Motion: swept circle against capsules (walls), discs (obstacles, robots); slide on contact


@njit(cache=True)
def _sweep_disc(
    x: float, y: float, dx: float, dy: float, cx: float, cy: float, rr: float, best: float
) -> float:
    """Earliest fraction in [0, best) at which a point moving by (dx, dy) reaches distance rr."""
    mx = x - cx
    my = y - cy
    b = mx * dx + my * dy
    if b >= 0.0:  # not approaching
        return best
    c = mx * mx + my * my - rr * rr
    if c <= 0.0:  # touching (or numerically inside) and approaching: blocked at once
        return 0.0
    a = dx * dx + dy * dy
    if a == 0.0:  # a move too small to square (underflow): nothing to sweep
        return best
    disc = b * b - a * c
    if disc < 0.0:
        return best
    t = (-b - math.sqrt(disc)) / a
    if t < 0.0:
        t = 0.0
    return t if t < best else best


@njit(cache=True)
def _earliest_contact(
    i: int,
    x: float,
    y: float,
    dx: float,
    dy: float,
    pos: np.ndarray,
    segs: np.ndarray,
    circs: np.ndarray,
    s0: int,
    s1: int,
    seg_idx: np.ndarray,
    c0: int,
    c1: int,
    circ_idx: np.ndarray,
    near: np.ndarray,
    m: int,
    params: np.ndarray,
) -> tuple[float, float, float]:
    """The first contact ``(fraction, normal_x, normal_y)`` of the move; fraction 2 = none."""
    radius = params[P_RADIUS]
    best = _NO_HIT
    bnx = 0.0
    bny = 0.0
    reach = radius + math.sqrt(dx * dx + dy * dy)
    for j in range(s0, s1):
        w = seg_idx[j]
        ax = segs[w, 0]
        ay = segs[w, 1]
        nx = segs[w, 4]
        ny = segs[w, 5]
        s = (x - ax) * nx + (y - ay) * ny
        if s > reach or s < -reach:  # the wall's line is out of reach of this move
            continue
        ex = segs[w, 2]
        ey = segs[w, 3]
        length = segs[w, 6]
        if s < 0.0:
            s = -s
            nx = -nx
            ny = -ny
        ds = dx * nx + dy * ny  # rate of change of the distance to the line
        if ds < 0.0:
            t = (s - radius) / -ds
            if t < 0.0:
                t = 0.0
            if t < best:
                u = ((x + t * dx - ax) * ex + (y + t * dy - ay) * ey) / (length * length)
                if u >= 0.0 and u <= 1.0:
                    best = t
                    bnx = nx
                    bny = ny
        for end in range(2):
            px = ax + end * ex
            py = ay + end * ey
            t = _sweep_disc(x, y, dx, dy, px, py, radius, best)
            if t < best:
                best = t
                hx = x + t * dx - px
                hy = y + t * dy - py
                hl = math.sqrt(hx * hx + hy * hy)
                bnx = hx / hl if hl > 0.0 else 0.0
                bny = hy / hl if hl > 0.0 else 0.0
    for j in range(c0, c1):
        o = circ_idx[j]
        t = _sweep_disc(x, y, dx, dy, circs[o, 0], circs[o, 1], radius + circs[o, 2], best)
        if t < best:
            best = t
            hx = x + t * dx - circs[o, 0]
            hy = y + t * dy - circs[o, 1]
            hl = math.sqrt(hx * hx + hy * hy)
            bnx = hx / hl if hl > 0.0 else 0.0
            bny = hy / hl if hl > 0.0 else 0.0
    for q in range(m):
        j = near[q]
        ox = pos[j, 0]
        oy = pos[j, 1]
        t = _sweep_disc(x, y, dx, dy, ox, oy, 2.0 * radius, best)
        if t < best:
            best = t
            hx = x + t * dx - ox
            hy = y + t * dy - oy
            hl = math.sqrt(hx * hx + hy * hy)
            bnx = hx / hl if hl > 0.0 else 0.0
            bny = hy / hl if hl > 0.0 else 0.0
    return best, bnx, bny


@njit(cache=True)
def clearance(
    i: int,
    x: float,
    y: float,
    pos: np.ndarray,
    segs: np.ndarray,
    circs: np.ndarray,
    s0: int,
    s1: int,
    seg_idx: np.ndarray,
    c0: int,
    c1: int,
    circ_idx: np.ndarray,
    near: np.ndarray,
    m: int,
    params: np.ndarray,
) -> float:
    """The gap between robot ``i`` placed at (x, y) and the nearest candidate wall or body."""
    radius = params[P_RADIUS]
    gap = math.inf
    for j in range(s0, s1):
        w = seg_idx[j]
        ax = segs[w, 0]
        ay = segs[w, 1]
        ex = segs[w, 2]
        ey = segs[w, 3]
        u = ((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey)
        u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
        d = math.sqrt((ax + u * ex - x) ** 2 + (ay + u * ey - y) ** 2) - radius
        if d < gap:
            gap = d
    for j in range(c0, c1):
        o = circ_idx[j]
        d = math.sqrt((circs[o, 0] - x) ** 2 + (circs[o, 1] - y) ** 2) - radius - circs[o, 2]
        if d < gap:
            gap = d
    for q in range(m):
        j = near[q]
        d = math.sqrt((pos[j, 0] - x) ** 2 + (pos[j, 1] - y) ** 2) - 2.0 * radius
        if d < gap:
            gap = d
    return gap


@njit(cache=True)
def move_one(
    i: int,
    out0: float,
    out1: float,
    pos: np.ndarray,
    speeds: np.ndarray,
    rng: np.ndarray,
    segs: np.ndarray,
    circs: np.ndarray,
    seg_start: np.ndarray,
    seg_idx: np.ndarray,
    circ_start: np.ndarray,
    circ_idx: np.ndarray,
    rstart: np.ndarray,
    ritems: np.ndarray,
    near: np.ndarray,
    params: np.ndarray,
) -> None:
    """Drive robot ``i`` by its two outputs for one dt; record the speeds it actually moved."""
    noise = params[P_MOTOR_NOISE]
    if noise > 0.0:
        out0 += noise * normal(rng, i)
        out1 += noise * normal(rng, i)
    out0 = -1.0 if out0 < -1.0 else (1.0 if out0 > 1.0 else out0)
    out1 = -1.0 if out1 < -1.0 else (1.0 if out1 > 1.0 else out1)
    v_max = params[P_VMAX]
    w_max = params[P_WMAX]
    dt = params[P_DT]
    if params[P_WHEELS] != 0.0:
        left = out0 * v_max
        right = out1 * v_max
        v = 0.5 * (left + right)
        w = (right - left) / params[P_AXLE]
    else:
        v = out0 * v_max
        w = out1 * w_max
    x0 = pos[i, 0]
    y0 = pos[i, 1]
    heading = pos[i, 2]
    mid = heading + 0.5 * w * dt
    dx = v * dt * math.cos(mid)
    dy = v * dt * math.sin(mid)
    cell = _cell(x0, y0, params)
    s0 = seg_start[cell]
    s1 = seg_start[cell + 1]
    c0 = circ_start[cell]
    c1 = circ_start[cell + 1]
    skin = params[P_SKIN]
    m = 0
    if params[P_SHARED] != 0.0:
        # Others moved at most v_max dt since the hash was built: widen the search by that.
        reach = 2.0 * params[P_RADIUS] + 2.0 * v_max * dt
        m = near_robots(i, x0, y0, reach, pos, params, rstart, ritems, near)
    x = x0
    y = y0
    touched = False
    for _ in range(3):  # move, then slide along up to two contacts
        if dx * dx + dy * dy == 0.0:  # nothing (representable) left to move
            break
        t, nx, ny = _earliest_contact(
            i, x, y, dx, dy, pos, segs, circs, s0, s1, seg_idx, c0, c1, circ_idx, near, m, params
        )
        if t >= 1.0:
            x += dx
            y += dy
            break
        touched = True
        rate = -(dx * nx + dy * ny)  # approach speed along the contact normal, per unit fraction
        safe = t - skin / rate if rate > 0.0 else t
        if safe < 0.0:
            safe = 0.0
        x += safe * dx
        y += safe * dy
        rest = 1.0 - safe
        dx *= rest
        dy *= rest
        dn = dx * nx + dy * ny
        if dn < 0.0:  # keep only the tangential part of what is left: slide
            dx -= dn * nx
            dy -= dn * ny
    if touched and (x != x0 or y != y0):
        gap = clearance(
            i, x, y, pos, segs, circs, s0, s1, seg_idx, c0, c1, circ_idx, near, m, params
        )
        if gap < 0.0:
            gap0 = clearance(
                i, x0, y0, pos, segs, circs, s0, s1, seg_idx, c0, c1, circ_idx, near, m, params
            )
            if gap < gap0:  # never end deeper than we started (rounding guard)
                x = x0
                y = y0
    heading += w * dt
    while heading > math.pi:
        heading -= _TWO_PI
    while heading <= -math.pi:
        heading += _TWO_PI
    pos[i, 0] = x
    pos[i, 1] = y
    pos[i, 2] = heading
    moved = math.sqrt((x - x0) ** 2 + (y - y0) ** 2)
    speeds[i, 0] = moved / dt / v_max
    speeds[i, 1] = abs(w) / w_max


# ---------------------------------------------------------------------------------------------
# Drivers


@njit(cache=True)
def sense_all(
    pos: np.ndarray,
    readings: np.ndarray,
    rng: np.ndarray,
    segs: np.ndarray,
    circs: np.ndarray,
    seg_start: np.ndarray,
    seg_idx: np.ndarray,
    circ_start: np.ndarray,
    circ_idx: np.ndarray,
    rstart: np.ndarray,
    ritems: np.ndarray,
    near: np.ndarray,
    sensors: np.ndarray,
    params: np.ndarray,
) -> None:
    """The readings of every robot at its current pose (used by reset)."""
    if params[P_HASH] != 0.0:
        hash_robots(pos, params, rstart, ritems)
    for i in range(pos.shape[0]):
        sense_one(
            i, pos, readings, rng, segs, circs, seg_start, seg_idx, circ_start, circ_idx, rstart, ritems, near,
            sensors, params,
        )  # fmt: skip


@njit(cache=True)
def step_batch(
    outputs: np.ndarray,
    pos: np.ndarray,
    readings: np.ndarray,
    speeds: np.ndarray,
    rewards: np.ndarray,
    rng: np.ndarray,
    segs: np.ndarray,
    circs: np.ndarray,
    seg_start: np.ndarray,
    seg_idx: np.ndarray,
    circ_start: np.ndarray,
    circ_idx: np.ndarray,
    rstart: np.ndarray,
    ritems: np.ndarray,
    near: np.ndarray,
    sensors: np.ndarray,
    params: np.ndarray,
) -> None:
    """One step of every robot: all move (in index order), then all sense, then rewards."""
    n = pos.shape[0]
    hashed = params[P_HASH] != 0.0
    if hashed:
        hash_robots(pos, params, rstart, ritems)
    for i in range(n):
        move_one(
            i, outputs[i, 0], outputs[i, 1], pos, speeds, rng, segs, circs, seg_start, seg_idx,
            circ_start, circ_idx, rstart, ritems, near, params,
        )  # fmt: skip
    if hashed:
        hash_robots(pos, params, rstart, ritems)
    for i in range(n):
        sense_one(
            i, pos, readings, rng, segs, circs, seg_start, seg_idx, circ_start, circ_idx, rstart, ritems, near,
            sensors, params,
        )  # fmt: skip
        rewards[i] = fitness(speeds[i, 0], speeds[i, 1], readings[i])


@njit(cache=True)
def _slot_robot(
    i: int,
    genomes: np.ndarray,
    recovery: int,
    evaluation: int,
    pos: np.ndarray,
    readings: np.ndarray,
    speeds: np.ndarray,
    rng: np.ndarray,
    segs: np.ndarray,
    circs: np.ndarray,
    seg_start: np.ndarray,
    seg_idx: np.ndarray,
    circ_start: np.ndarray,
    circ_idx: np.ndarray,
    rstart: np.ndarray,
    ritems: np.ndarray,
    near: np.ndarray,
    sensors: np.ndarray,
    params: np.ndarray,
    traj: np.ndarray,
    record: bool,
) -> float:
    """A whole slot of robot ``i`` alone in its copy of the arena; returns its fitness."""
    n_sensors = sensors.shape[0]
    out = np.empty(2)
    total = 0.0
    if record:
        traj[i, 0, 0] = pos[i, 0]
        traj[i, 0, 1] = pos[i, 1]
        traj[i, 0, 2] = pos[i, 2]
    for step in range(recovery + evaluation):
        perceptron(genomes[i], readings[i], n_sensors, out)
        move_one(
            i, out[0], out[1], pos, speeds, rng, segs, circs, seg_start, seg_idx, circ_start,
            circ_idx, rstart, ritems, near, params,
        )  # fmt: skip
        sense_one(
            i, pos, readings, rng, segs, circs, seg_start, seg_idx, circ_start, circ_idx, rstart, ritems, near,
            sensors, params,
        )  # fmt: skip
        if step >= recovery:
            total += fitness(speeds[i, 0], speeds[i, 1], readings[i])
        if record:
            traj[i, step + 1, 0] = pos[i, 0]
            traj[i, step + 1, 1] = pos[i, 1]
            traj[i, step + 1, 2] = pos[i, 2]
    return total


@njit(cache=True)
def slot_independent(
    genomes: np.ndarray,
    recovery: int,
    evaluation: int,
    pos: np.ndarray,
    readings: np.ndarray,
    speeds: np.ndarray,
    rng: np.ndarray,
    segs: np.ndarray,
    circs: np.ndarray,
    seg_start: np.ndarray,
    seg_idx: np.ndarray,
    circ_start: np.ndarray,
    circ_idx: np.ndarray,
    rstart: np.ndarray,
    ritems: np.ndarray,
    near: np.ndarray,
    sensors: np.ndarray,
    params: np.ndarray,
    traj: np.ndarray,
    record: bool,
    fit: np.ndarray,
) -> None:
    """A slot for robots in their own arena copies, one after the other (one thread)."""
    for i in range(pos.shape[0]):
        fit[i] = _slot_robot(
            i, genomes, recovery, evaluation, pos, readings, speeds, rng, segs, circs,
            seg_start, seg_idx, circ_start, circ_idx, rstart, ritems, near, sensors, params, traj, record,
        )  # fmt: skip


@njit(cache=True, parallel=True)
def slot_independent_parallel(
    genomes: np.ndarray,
    recovery: int,
    evaluation: int,
    pos: np.ndarray,
    readings: np.ndarray,
    speeds: np.ndarray,
    rng: np.ndarray,
    segs: np.ndarray,
    circs: np.ndarray,
    seg_start: np.ndarray,
    seg_idx: np.ndarray,
    circ_start: np.ndarray,
    circ_idx: np.ndarray,
    rstart: np.ndarray,
    ritems: np.ndarray,
    near: np.ndarray,
    sensors: np.ndarray,
    params: np.ndarray,
    traj: np.ndarray,
    record: bool,
    fit: np.ndarray,
) -> None:
    """The same slot with robots spread over numba's threads (they never interact)."""
    for i in prange(pos.shape[0]):
        fit[i] = _slot_robot(
            i, genomes, recovery, evaluation, pos, readings, speeds, rng, segs, circs,
            seg_start, seg_idx, circ_start, circ_idx, rstart, ritems, near, sensors, params, traj, record,
        )  # fmt: skip


@njit(cache=True)
def slot_shared(
    genomes: np.ndarray,
    recovery: int,
    evaluation: int,
    pos: np.ndarray,
    readings: np.ndarray,
    speeds: np.ndarray,
    rng: np.ndarray,
    segs: np.ndarray,
    circs: np.ndarray,
    seg_start: np.ndarray,
    seg_idx: np.ndarray,
    circ_start: np.ndarray,
    circ_idx: np.ndarray,
    rstart: np.ndarray,
    ritems: np.ndarray,
    near: np.ndarray,
    sensors: np.ndarray,
    params: np.ndarray,
    traj: np.ndarray,
    record: bool,
    fit: np.ndarray,
) -> None:
    """A slot for robots sharing one arena: each step all decide, all move in order, all sense."""
    n = pos.shape[0]
    n_sensors = sensors.shape[0]
    outputs = np.empty((n, 2))
    rewards = np.empty(n)
    for i in range(n):
        fit[i] = 0.0
        if record:
            traj[i, 0, 0] = pos[i, 0]
            traj[i, 0, 1] = pos[i, 1]
            traj[i, 0, 2] = pos[i, 2]
    for step in range(recovery + evaluation):
        for i in range(n):
            perceptron(genomes[i], readings[i], n_sensors, outputs[i])
        step_batch(
            outputs, pos, readings, speeds, rewards, rng, segs, circs, seg_start, seg_idx,
            circ_start, circ_idx, rstart, ritems, near, sensors, params,
        )  # fmt: skip
        for i in range(n):
            if step >= recovery:
                fit[i] += rewards[i]
            if record:
                traj[i, step + 1, 0] = pos[i, 0]
                traj[i, step + 1, 1] = pos[i, 1]
                traj[i, step + 1, 2] = pos[i, 2]


@njit(cache=True)
def perceptron_batch(genomes: np.ndarray, readings: np.ndarray) -> np.ndarray:
    """The outputs ``(n, 2)`` of each robot's perceptron on its readings (compiled twin)."""
    n = readings.shape[0]
    outputs = np.empty((n, 2))
    for i in range(n):
        perceptron(genomes[i], readings[i], readings.shape[1], outputs[i])
    return outputs
