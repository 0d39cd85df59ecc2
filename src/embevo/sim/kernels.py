"""Compiled (numba) kernels: perceptron, ray-cast sensors, swept-circle motion, fitness.

Everything a step does for one robot lives in the functions below, and the per-step driver
(:func:`step_batch`) and the whole-slot drivers (:func:`slot_independent`, :func:`slot_shared`)
all call the same ones, so the paths give bit-identical results. There is no separate
threaded kernel: :func:`slot_independent` runs a range of robots and releases the GIL, so
:mod:`embevo.sim.world` runs disjoint ranges on a few Python threads at once. Every kernel is
compiled on its first call and cached on disk (``cache=True``).

A world reaches the kernels as four bundles (named tuples, built by :mod:`embevo.sim.world`):

* :class:`Geometry`: the arena's walls ``segs (W, 7)`` (``ax, ay, ex, ey, nx, ny, length``:
  start, direction ``B - A``, unit normal, length), discs ``circs (K, 3)`` (``x, y, r``) and
  the broad-phase grid: cell ``c`` has the list ``l = cell_list[c]`` of the walls
  ``seg_idx[lists[l, 0]:lists[l, 1]]`` and discs ``circ_idx[lists[l, 2]:lists[l, 3]]``
  within sensing or moving reach (cells with the same walls and discs share one list).
* :class:`Model`: the robot model (sensors ``(S, 3)`` = ``cos, sin, range``; body, drive,
  noise levels).
* :class:`State`: what moves: poses, readings, measured speeds, one splitmix64 noise stream
  per robot.
* :class:`Crowd`: robots sharing an arena: a cell list of the robots (rebuilt each phase of
  a step, cells at least as wide as any neighbour search, so a search reads 3 x 3 cells at
  most) and a scratch list of neighbours.

A world with energy items, lights, an energy model or coverage (:mod:`embevo.sim.senses`)
has wider bundles (:data:`GeometryObjects`, :data:`ModelObjects`, :data:`StateObjects`: the
same fields, then the objects') and runs the object variants of the step (``OBJECTS``: the
same source compiled with the objects' code; ``compile_drivers(..., objects=True)``,
``sense_all_objects``, ``sense_some_objects``, :data:`OBJECT_DRIVERS`).

The controller and the reward are plugged in as compiled functions (``controller(genomes,
state, i, out)``, ``reward(state, i, step)``): :func:`compile_drivers`
compiles the drivers' Python source around them; the module's entry points (and their disk
cache) bind the perceptron and the obstacle-avoidance fitness. ``error_model="numpy"``
everywhere: a float division never checks for zero (none here can divide by zero).
"""

from __future__ import annotations

import hashlib
import math
from collections import namedtuple
from pathlib import Path
from types import FunctionType
from typing import Any, NamedTuple

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.core.datamodel import models
from numba.extending import intrinsic, register_model

from embevo.sim import senses
from embevo.sim.senses import after_move, begin_coverage, rays_circle, sense_extra
from embevo.sim.senses import cell_index as _cell

SKIN = 1e-7  # metres: the gap a stopped robot keeps from what it touched
AROUND = 7  # neighbours a robot's move keeps for its rays (more: its rays search anew)
_NO_HIT = 2.0  # a sweep fraction meaning "no contact within this move"

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_TWO_PI = 2.0 * math.pi


def _probe_blas_lazily() -> None:
    """Let numba's start-up look for scipy's BLAS without importing ``scipy.linalg``.

    Why: the first kernel of a process, compiled or loaded from the cache, makes numba
    import its array functions (``numba.np.arraymath``), which check at import that a BLAS
    is available by importing ``scipy.linalg.cython_blas``: all of ``scipy.linalg``, about
    0.2 s of CPU (half a cached kernel's first call) in every process, for functions these
    kernels never call. Here that check asks only whether scipy is installed; a function
    that uses the BLAS (``np.dot``) still imports it, with numba's own check, when it is
    compiled. Nothing is done if numba's array functions or ``scipy.linalg`` are loaded
    already, or if numba has changed."""
    import importlib.util
    import sys

    if "numba.np.arraymath" in sys.modules or "scipy.linalg" in sys.modules:
        return
    try:
        from numba.np import linalg
    except ImportError:  # pragma: no cover - another numba
        return
    full = getattr(linalg, "ensure_blas", None)
    if full is None:  # pragma: no cover - another numba
        return

    def installed() -> None:
        if importlib.util.find_spec("scipy") is None:
            raise ImportError("scipy 0.16+ is required for linear algebra")

    linalg.ensure_blas = installed
    try:
        from numba.np import arraymath
    finally:
        linalg.ensure_blas = full
    if getattr(arraymath, "ensure_blas", None) is installed:
        arraymath.ensure_blas = full


_probe_blas_lazily()
_OPTIONS = {"cache": True, "error_model": "numpy"}
kernel = njit(**_OPTIONS)
# The two big steps of a robot-step (sense_one, move_one) are inlined into their callers
# (numba IR): a call of a compiled function takes every array of the bundles it is given with
# a call of NRT_incref at its entry and NRT_decref at its exit (even a borrowed array's,
# which tests for null): some 80 calls per robot-step, a third of its time. Costs about 2 s
# of compilation, once (the cache keeps it).
inlined = njit(inline="always", **_OPTIONS)


class BorrowedArray(types.Array):
    """An array type that numba never reference-counts: an array that its caller keeps alive.

    Why: numba counts references to every array a compiled function is given, with a call
    of ``NRT_incref`` at its entry and of ``NRT_decref`` at its exit for each one (an atomic
    operation, or for an array without an owner a test of a null pointer; either way a call
    that the optimiser cannot see through, so it also reloads what it held in registers). A
    robot-step hands the bundles' twenty-odd arrays to several functions: some hundred such
    calls, about a third of its time. Views and copies of a borrowed array are plain arrays.
    """

    def __init__(self, dtype: Any, ndim: int, layout: str, readonly: bool = False) -> None:
        plain = types.Array(dtype, ndim, layout, readonly=readonly)
        super().__init__(dtype, ndim, layout, readonly=readonly, name=f"borrowed {plain.name}")


@register_model(BorrowedArray)
class _BorrowedArrayModel(models.ArrayModel):
    """An array's layout, with no owner for numba's reference counting to find."""

    def traverse(self, builder: Any) -> list:
        return []


def _borrowed_type(ty: Any) -> Any:
    if isinstance(ty, types.Array) and not isinstance(ty, BorrowedArray):
        return BorrowedArray(ty.dtype, ty.ndim, ty.layout, readonly=not ty.mutable)
    if isinstance(ty, types.NamedTuple):
        return types.NamedTuple([_borrowed_type(t) for t in ty.types], ty.instance_class)
    return ty


@intrinsic
def borrow(typingctx, bundle):  # noqa: ARG001 (numba's signature)
    """The bundle (or array) again, its arrays of type :class:`BorrowedArray` (and without an
    owner: a null meminfo), for as long as the caller keeps the originals alive.

    The drivers borrow their bundles once, so that nothing in the robot loop counts
    references (numba's threaded loops do the same to their arrays, which is why a
    ``prange`` loop was fast on one thread and a ``range`` loop was not).
    """
    result = _borrowed_type(bundle)

    def plain(context, builder, ty, out_ty, value):
        if not isinstance(ty, types.Array):
            return value
        ary = context.make_array(ty)(context, builder, value=value)
        out = context.make_array(out_ty)(context, builder)
        for name in ("nitems", "itemsize", "data", "shape", "strides"):
            setattr(out, name, getattr(ary, name))
        out.meminfo = cgutils.get_null_value(out.meminfo.type)
        out.parent = cgutils.get_null_value(out.parent.type)
        return out._getvalue()

    def codegen(context, builder, signature, args):
        ty = signature.args[0]
        if not isinstance(ty, types.BaseTuple):
            return plain(context, builder, ty, result, args[0])
        values = [
            plain(context, builder, t, r, builder.extract_value(args[0], k))
            for k, (t, r) in enumerate(zip(ty.types, result.types, strict=True))
        ]
        return context.make_tuple(builder, result, values)

    return result(bundle), codegen


class Geometry(NamedTuple):
    """The arena: walls, discs and the broad-phase grid that lists them per cell (all its
    indices ``int32``: a robot-step reads them at random, so they had better be small)."""

    segs: np.ndarray
    circs: np.ndarray
    cell_list: np.ndarray
    lists: np.ndarray
    seg_idx: np.ndarray
    circ_idx: np.ndarray
    x0: float
    y0: float
    inv_h: float
    nx: int
    ny: int


class Model(NamedTuple):
    """The robot model: sensors ``(S, 3)`` and their columns ``cos``, ``sin`` apart (for the
    rays' loops, in one vector), body, drive and noise levels."""

    sensors: np.ndarray
    ray_cos: np.ndarray
    ray_sin: np.ndarray
    radius: float
    v_max: float
    w_max: float
    dt: float
    wheels: bool
    axle: float
    sensor_noise: float
    motor_noise: float
    skin: float


class State(NamedTuple):
    """What changes from step to step, one row per robot (``start``: the pose where the
    current evaluation period began, for a reward; ``memory``: the controller's state, such
    as an Elman network's context, cleared by the slot drivers at each slot's start)."""

    pos: np.ndarray
    readings: np.ndarray
    speeds: np.ndarray
    rng: np.ndarray
    start: np.ndarray
    memory: np.ndarray


# A world with objects (energy items, lights, energy, coverage: `embevo.sim.senses`) has
# bundles of these wider types, the same fields first; a distance-only world keeps the narrow
# ones, so its kernels pass no more words from call to call than before (a 1-robot slot's
# step costs some 15% more with the wide bundles).
# Geometry: then the energy items ``items (I, 5)``, listed per cell of the same grid
# (``item_idx[item_start[c]:item_start[c + 1]]``), the lights ``(L, 7)``, the coverage grid.
GeometryObjects = namedtuple(
    "GeometryObjects",
    (*Geometry._fields, "items", "item_start", "item_idx", "lights", "cov_inv_h", "cov_nx",
     "cov_ny"),
)  # fmt: skip
# Model: then whether a step changes the world (``stepped``: items, lights, energy or
# coverage) and whether there are readings beyond the rays or a light (``extra``), the extra
# senses' first columns (-1: none) and the energy model.
ModelObjects = namedtuple(
    "ModelObjects",
    (*Model._fields, "stepped", "extra", "item_rays", "light_cos", "light_sin", "light_col",
     "energy_col", "ground_col", "energy_on", "e_max", "cost_step", "cost_speed"),
)  # fmt: skip
# State: then ``rays`` (how many of the first readings are the distance rays) and per robot
# its clock, energy, meal, light, coverage, and per arena copy when each item is back.
StateObjects = namedtuple(
    "StateObjects",
    (*State._fields, "rays", "clock", "energy", "gained", "light", "fresh", "item_back",
     "visited"),
)  # fmt: skip


class Crowd(NamedTuple):
    """Robots sharing one arena: who sees and bumps into whom.

    ``shared`` False: robots in their own arena copies (nothing else is read). ``hashed``:
    neighbours come from the cell list (``cell_start``, ``cell_items``) over the grid
    ``x0, y0, inv_h, nx, ny``; otherwise every robot is scanned. ``near``: scratch for one
    robot's neighbours. ``around (n, 1 + AROUND)``: per robot, how many others its move
    found within :func:`around_reach` (column 0) and the first ``AROUND`` of them, which its
    rays after the moves look among (instead of searching the cell list again). ``seen
    (n, 5)``: per robot (shared or not), the walls' grid cell where it last looked and that
    cell's four ranges (see :func:`cell_items`).
    """

    shared: bool
    hashed: bool
    x0: float
    y0: float
    inv_h: float
    nx: int
    ny: int
    cell_start: np.ndarray
    cell_items: np.ndarray
    near: np.ndarray
    around: np.ndarray
    seen: np.ndarray


# ---------------------------------------------------------------------------------------------
# Noise: splitmix64 per robot, Box-Muller normals


@kernel
def _next_u64(rng: np.ndarray, i: int) -> np.uint64:
    z = rng[i] + _GOLDEN
    rng[i] = z
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@kernel
def _uniform(rng: np.ndarray, i: int) -> float:
    """A float in (0, 1]: never 0, so that Box-Muller's log is finite."""
    return (float(_next_u64(rng, i) >> _S11) + 1.0) * (1.0 / 9007199254740992.0)


@kernel
def normal(rng: np.ndarray, i: int) -> float:
    """A standard normal draw from robot ``i``'s stream (one Box-Muller pair, cosine half)."""
    u1 = _uniform(rng, i)
    u2 = _uniform(rng, i)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(_TWO_PI * u2)


# ---------------------------------------------------------------------------------------------
# Controller and fitness (twins of embevo.core.controller.Perceptron and core.fitness)


_TINY = 2.0**-55  # below this, fdlibm's tanh(x) is x * (1 + x)


def _fdlibm_tanh(ax: float) -> float:
    """fdlibm's ``tanh`` (glibc's, musl's) of ``ax >= 0`` from its ``expm1``, written out."""
    if ax >= 22.0:
        return 1.0
    if ax >= 1.0:
        return 1.0 - 2.0 / (math.expm1(2.0 * ax) + 2.0)
    if ax < _TINY:
        return ax * (1.0 + ax)
    t = math.expm1(-2.0 * ax)
    return -t / (t + 2.0)


def _tanh_by_expm1() -> bool:
    """Whether this machine's ``math.tanh`` is :func:`_fdlibm_tanh`, bit for bit, on a
    spread of arguments (every branch, their edges): then the kernels compute it so."""
    values = [k / 37.0 for k in range(900)] + [2.0**-k for k in range(1, 80)]
    values += [math.nextafter(v, d) for v in (1.0, 22.0, _TINY) for d in (0.0, math.inf)]
    return all(_fdlibm_tanh(v) == math.tanh(v) for v in values)


# Computed from expm1 as libm does, where libm's tanh is fdlibm's (sampled with perf: the two
# tanh calls took a quarter of a 28-robot slot's kernel, tanh's own code 7 points of it).
TANH_BY_EXPM1 = _tanh_by_expm1()
_fdlibm_tanh_kernel = njit(inline="always", **_OPTIONS)(_fdlibm_tanh)


@kernel
def _tanh(x: float) -> float:
    """``math.tanh(x)``, bit for bit: libm's tanh is odd (it works on ``|x|`` and then
    gives the result ``x``'s sign), so it is computed on ``|x|`` here and the sign put back.
    Why: then the sign test inside it always goes one way; a robot's outputs' signs are a
    coin toss that the branch predictor keeps missing (about 4 ns a call in a large swarm).
    Where libm's tanh is fdlibm's (:data:`TANH_BY_EXPM1`), its formula on ``expm1`` is
    inlined here: no call of the tanh wrapper, and no call at all for ``|x| >= 22``."""
    if TANH_BY_EXPM1:
        return math.copysign(_fdlibm_tanh_kernel(abs(x)), x)
    return math.copysign(math.tanh(abs(x)), x)


@kernel
def perceptron(genome: np.ndarray, readings: np.ndarray, n_sensors: int, out: np.ndarray) -> None:
    """``out[o] = tanh(sum_k genome[o*(S+1)+k] * readings[k] + genome[o*(S+1)+S])``."""
    base = 0
    for o in range(out.shape[0]):
        total = 0.0
        for k in range(n_sensors):
            total += genome[base + k] * readings[k]
        total += genome[base + n_sensors]
        out[o] = _tanh(total)
        base += n_sensors + 1


@inlined
def perceptron_controller(genomes: np.ndarray, state: State, i: int, out: np.ndarray) -> None:
    """The controller hook: robot ``i``'s perceptron outputs into ``out[0:2]`` (no views).
    Inlined: called, it took the state bundle's six arrays as some 66 words pushed on the
    stack at every step."""
    readings = state.readings
    n_sensors = readings.shape[1]
    base = 0
    for o in range(2):
        total = 0.0
        for k in range(n_sensors):
            total += genomes[i, base + k] * readings[i, k]
        total += genomes[i, base + n_sensors]
        out[o] = _tanh(total)
        base += n_sensors + 1


@kernel
def _unit(x: float) -> float:
    x = -x if x < 0.0 else x
    return 1.0 if x > 1.0 else x


@kernel
def fitness(translational: float, rotational: float, readings: np.ndarray) -> float:
    """``V_t * (1 - V_r) * i`` with ``i`` the smallest reading, as in core.fitness."""
    nearest = 1.0
    for k in range(readings.shape[0]):
        if readings[k] < nearest:
            nearest = readings[k]
    if nearest < 0.0:
        nearest = 0.0
    return _unit(translational) * (1.0 - _unit(rotational)) * nearest


@inlined
def _avoidance(state: Any, i: int, n_rays: int) -> float:
    """:func:`fitness` of robot ``i``'s measured speeds and its first ``n_rays`` readings."""
    readings = state.readings
    nearest = 1.0
    for k in range(n_rays):
        if readings[i, k] < nearest:
            nearest = readings[i, k]
    if nearest < 0.0:
        nearest = 0.0
    return _unit(state.speeds[i, 0]) * (1.0 - _unit(state.speeds[i, 1])) * nearest


@inlined
def obstacle_avoidance(state: State, i: int, step: int) -> float:
    """The reward hook: :func:`fitness` of robot ``i``'s measured speeds and readings."""
    return _avoidance(state, i, state.readings.shape[1])


@inlined
def obstacle_avoidance_rays(state: Any, i: int, step: int) -> float:
    """:func:`obstacle_avoidance` over the distance rays only, the first ``state.rays``
    readings (the reward hook of a world with objects, whose robots may sense more)."""
    return _avoidance(state, i, state.rays)


# ---------------------------------------------------------------------------------------------
# Grids: the walls' broad phase and the robots' cell list


@kernel
def cell_items(
    geo: Geometry, x: float, y: float, seen: np.ndarray, i: int
) -> tuple[int, int, int, int]:
    """The walls ``seg_idx[s0:s1]`` and discs ``circ_idx[c0:c1]`` listed by the grid cell
    of (x, y): ``(s0, s1, c0, c1)``. ``seen[i]``: robot ``i``'s last cell and its ranges,
    so that a robot that stays in its cell (most steps) reads its own row only, not the
    grid (which it would read at random)."""
    cell = _cell(x, y, geo.x0, geo.y0, geo.inv_h, geo.nx, geo.ny)
    if seen[i, 0] != cell:
        row = geo.cell_list[cell]
        seen[i, 0] = cell
        for k in range(4):
            seen[i, k + 1] = geo.lists[row, k]
    return seen[i, 1], seen[i, 2], seen[i, 3], seen[i, 4]


@kernel
def hash_robots(crowd: Crowd, pos: np.ndarray) -> None:
    """Sort robots by cell (counting sort, in index order within a cell)."""
    start = crowd.cell_start
    items = crowd.cell_items
    n_cells = start.shape[0] - 1
    start[:] = 0
    for i in range(pos.shape[0]):
        c = _cell(pos[i, 0], pos[i, 1], crowd.x0, crowd.y0, crowd.inv_h, crowd.nx, crowd.ny)
        start[c + 1] += 1
    for c in range(n_cells):
        start[c + 1] += start[c]
    for i in range(pos.shape[0]):
        c = _cell(pos[i, 0], pos[i, 1], crowd.x0, crowd.y0, crowd.inv_h, crowd.nx, crowd.ny)
        items[start[c]] = i
        start[c] += 1
    for c in range(n_cells, 0, -1):  # the fill moved every start one cell on: move it back
        start[c] = start[c - 1]
    start[0] = 0


@kernel
def around_reach(model: Model) -> float:
    """How far a robot's move looks for others that its rays may see after the moves: the
    rays' reach plus how far it and another may move in the step, plus how far the other
    may have moved since the cell list was built."""
    far = 0.0
    for k in range(model.sensors.shape[0]):
        far = max(far, model.radius + model.sensors[k, 2])
    return far + model.radius + 3.0 * model.v_max * model.dt


@kernel
def near_robots(crowd: Crowd, i: int, x: float, y: float, reach: float, pos: np.ndarray) -> int:
    """Fill ``crowd.near`` with the other robots within ``reach`` of (x, y); return how many."""
    reach2 = reach * reach
    near = crowd.near
    m = 0
    if not crowd.hashed:
        for j in range(pos.shape[0]):
            if j != i and (pos[j, 0] - x) ** 2 + (pos[j, 1] - y) ** 2 <= reach2:
                near[m] = j
                m += 1
        return m
    inv_h = crowd.inv_h
    ix0 = max(0, int(math.floor((x - reach - crowd.x0) * inv_h)))
    ix1 = min(crowd.nx - 1, int(math.floor((x + reach - crowd.x0) * inv_h)))
    iy0 = max(0, int(math.floor((y - reach - crowd.y0) * inv_h)))
    iy1 = min(crowd.ny - 1, int(math.floor((y + reach - crowd.y0) * inv_h)))
    start = crowd.cell_start
    items = crowd.cell_items
    for iy in range(iy0, iy1 + 1):
        row = iy * crowd.nx
        for k in range(start[row + ix0], start[row + ix1 + 1]):  # a row's cells are contiguous
            j = items[k]
            near[m] = j  # kept (counted) only if near: no branch for the predictor to miss
            m += (j != i) & ((pos[j, 0] - x) ** 2 + (pos[j, 1] - y) ** 2 <= reach2)
    return m


# ---------------------------------------------------------------------------------------------
# Sensors


def _sense_one(
    i: int, geo: Geometry, model: Model, state: State, crowd: Crowd, moved: bool
) -> None:
    """Robot ``i``'s readings at its pose: rays vs walls, obstacles and (shared) other robots.

    ``moved``: every robot just moved (:func:`move_one`), so the others that robot ``i``'s
    rays may see are among those its move kept in ``crowd.around`` (else, and when it
    kept too few, they are searched in the cell list, which must be up to date)."""
    heading = state.pos[i, 2]
    sense_at(i, math.cos(heading), math.sin(heading), geo, model, state, crowd, moved)  # noqa: F821


def _sense_at(
    i: int, ch: float, sh: float, geo: Geometry, model: Model, state: State, crowd: Crowd,
    moved: bool,
) -> None:  # fmt: skip
    """:func:`sense_one` given ``ch, sh``, the cosine and sine of the robot's heading (as
    :func:`move_one` returns them: the same numbers, computed before its contact tests, so
    that the maths library's call overlaps them instead of waiting for the move's end)."""
    pos = state.pos
    best = state.readings  # row i is scratch: the nearest hit distance of each ray so far
    sensors = model.sensors
    segs = geo.segs
    radius = model.radius
    x = pos[i, 0]
    y = pos[i, 1]
    s0, s1, c0, c1 = cell_items(geo, x, y, crowd.seen, i)
    n_sensors = sensors.shape[0]
    ray_cos = model.ray_cos
    ray_sin = model.ray_sin
    far = 0.0
    for k in range(n_sensors):
        best[i, k] = radius + sensors[k, 2]
        if best[i, k] > far:
            far = best[i, k]
    for j in range(s0, s1):  # a far wall is skipped once
        w = geo.seg_idx[j]
        qx = segs[w, 0] - x
        qy = segs[w, 1] - y
        ex = segs[w, 2]
        ey = segs[w, 3]
        line = qx * segs[w, 4] + qy * segs[w, 5]
        if line >= far or line <= -far:
            continue
        cross = qx * ey - qy * ex
        for k in range(n_sensors):  # no branches: the rays of a wall in one vector
            dx = ch * ray_cos[k] - sh * ray_sin[k]
            dy = sh * ray_cos[k] + ch * ray_sin[k]
            den = dx * ey - dy * ex
            t = cross / den
            u = (qx * dy - qy * dx) / den
            hit = (den != 0.0) & (not t < 0.0) & (not t >= best[i, k]) & (u >= 0.0) & (u <= 1.0)
            best[i, k] = t if hit else best[i, k]
    m = 0
    if crowd.shared and moved and crowd.around[i, 0] < crowd.around.shape[1]:
        reach = far + radius
        reach2 = reach * reach
        for q in range(crowd.around[i, 0]):
            j = crowd.around[i, q + 1]
            crowd.near[m] = j
            m += (pos[j, 0] - x) ** 2 + (pos[j, 1] - y) ** 2 <= reach2
    elif crowd.shared:
        m = near_robots(crowd, i, x, y, far + radius, pos)
    # A ray's reading is its nearest hit: the same whatever the order of discs and robots.
    for j in range(c0, c1):
        o = geo.circ_idx[j]
        circ = geo.circs
        rays_circle(best, i, 0, x, y, ch, sh, ray_cos, ray_sin, circ[o, 0], circ[o, 1], circ[o, 2])
    for q in range(m):
        j = crowd.near[q]
        rays_circle(best, i, 0, x, y, ch, sh, ray_cos, ray_sin, pos[j, 0], pos[j, 1], radius)
    if OBJECTS:  # noqa: SIM102 (a compile-time constant: numba prunes the branch, see below)
        if model.extra:
            sense_extra(i, x, y, ch, sh, geo, model, state, 0 if crowd.shared else i)
    noise = model.sensor_noise
    for k in range(n_sensors):
        value = (best[i, k] - radius) / sensors[k, 2]
        if noise > 0.0:
            value += noise * normal(state.rng, i)
        best[i, k] = 0.0 if value < 0.0 else (1.0 if value > 1.0 else value)


# ---------------------------------------------------------------------------------------------
# Motion: swept circle against capsules (walls), discs (obstacles, robots); slide on contact


@kernel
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


@kernel
def _contact_normal(x: float, y: float, dx: float, dy: float, t: float, cx: float, cy: float):
    """The unit normal at the contact point of a sweep that touched a disc centred (cx, cy)."""
    hx = x + t * dx - cx
    hy = y + t * dy - cy
    hl = math.sqrt(hx * hx + hy * hy)
    return (hx / hl if hl > 0.0 else 0.0), (hy / hl if hl > 0.0 else 0.0)


@inlined
def _earliest_contact(
    x: float, y: float, dx: float, dy: float, cell: tuple[int, int, int, int], geo: Geometry,
    radius: float, pos: np.ndarray, near: np.ndarray, m: int,
) -> tuple[float, float, float]:  # fmt: skip
    """The first contact ``(fraction, normal_x, normal_y)`` of the move; fraction 2 = none."""
    segs = geo.segs
    best = _NO_HIT
    bnx = 0.0
    bny = 0.0
    reach = radius + math.sqrt(dx * dx + dy * dy)
    for j in range(cell[0], cell[1]):
        w = geo.seg_idx[j]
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
                bnx, bny = _contact_normal(x, y, dx, dy, t, px, py)
    circs = geo.circs
    for j in range(cell[2], cell[3]):
        o = geo.circ_idx[j]
        t = _sweep_disc(x, y, dx, dy, circs[o, 0], circs[o, 1], radius + circs[o, 2], best)
        if t < best:
            best = t
            bnx, bny = _contact_normal(x, y, dx, dy, t, circs[o, 0], circs[o, 1])
    for q in range(m):
        j = near[q]
        t = _sweep_disc(x, y, dx, dy, pos[j, 0], pos[j, 1], 2.0 * radius, best)
        if t < best:
            best = t
            bnx, bny = _contact_normal(x, y, dx, dy, t, pos[j, 0], pos[j, 1])
    return best, bnx, bny


@kernel  # called only after a contact: not inlined (inlined, each driver took 1.7 s more to compile)
def clearance(
    x: float, y: float, cell: tuple[int, int, int, int], geo: Geometry, radius: float,
    pos: np.ndarray, near: np.ndarray, m: int,
) -> float:  # fmt: skip
    """The gap between a robot placed at (x, y) and the nearest candidate wall or body."""
    segs = geo.segs
    circs = geo.circs
    gap = math.inf
    for j in range(cell[0], cell[1]):
        w = geo.seg_idx[j]
        ax = segs[w, 0]
        ay = segs[w, 1]
        ex = segs[w, 2]
        ey = segs[w, 3]
        u = ((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey)
        u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
        d = math.sqrt((ax + u * ex - x) ** 2 + (ay + u * ey - y) ** 2) - radius
        if d < gap:
            gap = d
    for j in range(cell[2], cell[3]):
        o = geo.circ_idx[j]
        d = math.sqrt((circs[o, 0] - x) ** 2 + (circs[o, 1] - y) ** 2) - radius - circs[o, 2]
        if d < gap:
            gap = d
    for q in range(m):
        j = near[q]
        d = math.sqrt((pos[j, 0] - x) ** 2 + (pos[j, 1] - y) ** 2) - 2.0 * radius
        if d < gap:
            gap = d
    return gap


def _move_one(
    i: int, out0: float, out1: float, geo: Geometry, model: Model, state: State, crowd: Crowd
) -> tuple[float, float]:
    """Drive robot ``i`` by its two outputs for one dt; record the speeds it actually moved.
    Returns the cosine and sine of its new heading (for :func:`sense_at`)."""
    pos = state.pos
    noise = model.motor_noise
    if noise > 0.0:
        out0 += noise * normal(state.rng, i)
        out1 += noise * normal(state.rng, i)
    out0 = -1.0 if out0 < -1.0 else (1.0 if out0 > 1.0 else out0)
    out1 = -1.0 if out1 < -1.0 else (1.0 if out1 > 1.0 else out1)
    if OBJECTS:  # noqa: SIM102
        if model.energy_on and not state.energy[i] > 0.0:  # out of energy: it stops
            out0 = 0.0
            out1 = 0.0
    v_max = model.v_max
    w_max = model.w_max
    dt = model.dt
    radius = model.radius
    if model.wheels:
        left = out0 * v_max
        right = out1 * v_max
        v = 0.5 * (left + right)
        w = (right - left) / model.axle
    else:
        v = out0 * v_max
        w = out1 * w_max
    x0 = pos[i, 0]
    y0 = pos[i, 1]
    heading = pos[i, 2]
    mid = heading + 0.5 * w * dt
    dx = v * dt * math.cos(mid)
    dy = v * dt * math.sin(mid)
    heading += w * dt
    while heading > math.pi:
        heading -= _TWO_PI
    while heading <= -math.pi:
        heading += _TWO_PI
    # The new heading's cosine and sine for the rays (sense_at), here: the call need not wait
    # for the contact tests, which need only the move's (the two run side by side).
    ch = math.cos(heading)
    sh = math.sin(heading)
    cell = cell_items(geo, x0, y0, crowd.seen, i)
    m = 0
    near = crowd.near
    if crowd.shared:
        # The others within reach of its rays after the moves (kept for sense_one), then
        # among them, in the same order, those within reach of this move: others moved at
        # most v_max dt since the cell list was built, so the search is widened by that.
        found = near_robots(crowd, i, x0, y0, around_reach(model), pos)
        crowd.around[i, 0] = found
        for q in range(min(found, crowd.around.shape[1] - 1)):
            crowd.around[i, q + 1] = near[q]
        reach = 2.0 * radius + 2.0 * v_max * dt
        reach2 = reach * reach
        for q in range(found):
            j = near[q]
            near[m] = j
            m += (pos[j, 0] - x0) ** 2 + (pos[j, 1] - y0) ** 2 <= reach2
    x = x0
    y = y0
    touched = False
    for _ in range(3):  # move, then slide along up to two contacts
        if dx * dx + dy * dy == 0.0:  # nothing (representable) left to move
            break
        t, nx, ny = _earliest_contact(x, y, dx, dy, cell, geo, radius, pos, near, m)
        if t >= 1.0:
            x += dx
            y += dy
            break
        touched = True
        rate = -(dx * nx + dy * ny)  # approach speed along the contact normal, per unit fraction
        safe = t - model.skin / rate if rate > 0.0 else t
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
        gap = clearance(x, y, cell, geo, radius, pos, near, m)
        if gap < 0.0 and gap < clearance(x0, y0, cell, geo, radius, pos, near, m):
            x = x0  # never end deeper than we started (rounding guard)
            y = y0
    pos[i, 0] = x
    pos[i, 1] = y
    pos[i, 2] = heading
    moved = math.sqrt((x - x0) ** 2 + (y - y0) ** 2)
    state.speeds[i, 0] = moved / dt / v_max
    state.speeds[i, 1] = abs(w) / w_max
    if OBJECTS:  # noqa: SIM102
        if model.stepped:
            after_move(i, geo, model, state, 0 if crowd.shared else i)
    return ch, sh


# The distance-only step, and the step of a world with objects (items, lights, energy,
# coverage: `embevo.sim.senses`): the same source, ``OBJECTS`` a constant of each. The object
# variants live in a namespace of their own, where the drivers of such worlds are compiled.
# (The namespace, OBJECT_SPACE, is made at the end of this module, once all is defined.)
OBJECTS = False
sense_one = inlined(_sense_one)
sense_at = inlined(_sense_at)
move_one = inlined(_move_one)


# ---------------------------------------------------------------------------------------------
# Drivers
#
# The drivers below are plain Python functions that name the hooks ``controller`` and
# ``reward`` as globals; :func:`compile_drivers` compiles them in a namespace where those
# names are the wanted compiled functions (a hook is then a constant of the machine code:
# passed as an argument instead, it would be a run-time address that numba cannot cache).


def _sense_all(geo: Geometry, model: Model, state: State, crowd: Crowd) -> None:
    """The readings of every robot at its current pose (used by reset)."""
    geo, model, state, crowd = borrow(geo), borrow(model), borrow(state), borrow(crowd)
    if crowd.hashed:
        hash_robots(crowd, state.pos)
    for i in range(state.pos.shape[0]):
        sense_one(i, geo, model, state, crowd, False)


def _sense_some(
    robots: np.ndarray, geo: Geometry, model: Model, state: State, crowd: Crowd
) -> None:
    """The readings of robots ``robots`` (each in its own arena copy) at their poses."""
    geo, model, state, crowd = borrow(geo), borrow(model), borrow(state), borrow(crowd)
    for q in range(robots.shape[0]):
        sense_one(robots[q], geo, model, state, crowd, False)


@kernel
def _record(traj: np.ndarray, i: int, step: int, pos: np.ndarray) -> None:
    traj[i, step, 0] = pos[i, 0]
    traj[i, step, 1] = pos[i, 1]
    traj[i, step, 2] = pos[i, 2]


@kernel
def _slot_begins(
    lo: int, hi: int, first: int, state: State, traj: np.ndarray, record: bool
) -> None:
    """Where a slot (or its part from step ``first``) begins for robots ``lo`` to ``hi - 1``:
    their poses recorded, and at the slot's first step their controllers' memory cleared."""
    for i in range(lo, hi):
        if record:
            _record(traj, i, 0, state.pos)
        if first == 0:
            for k in range(state.memory.shape[1]):
                state.memory[i, k] = 0.0


@kernel
def _evaluation_begins(lo: int, hi: int, state: State) -> None:
    """The evaluation period of robots ``lo`` to ``hi - 1`` begins: ``start`` is their pose."""
    for i in range(lo, hi):
        for k in range(3):
            state.start[i, k] = state.pos[i, k]


def _step_all(
    outputs: np.ndarray, rewards: np.ndarray, geo: Geometry, model: Model, state: State,
    crowd: Crowd, step: int,
) -> None:  # fmt: skip
    """One step of every robot: all move (in index order), then all sense, then rewards."""
    n = state.pos.shape[0]
    if crowd.hashed:
        hash_robots(crowd, state.pos)
    crowded = False  # a robot kept too few neighbours for its rays: they search anew
    for i in range(n):
        move_one(i, outputs[i, 0], outputs[i, 1], geo, model, state, crowd)
        crowded |= crowd.shared and crowd.around[i, 0] >= crowd.around.shape[1]
    if crowded and crowd.hashed:
        hash_robots(crowd, state.pos)
    for i in range(n):
        sense_one(i, geo, model, state, crowd, True)
        rewards[i] = reward(state, i, step)  # noqa: F821


def _step_batch(
    outputs: np.ndarray, rewards: np.ndarray, geo: Geometry, model: Model, state: State,
    crowd: Crowd, step: int,
) -> None:  # fmt: skip
    """:func:`_step_all` on borrowed bundles (the per-step entry point; ``step``: the
    reward's step, the steps since the world's reset)."""
    geo, model, state, crowd = borrow(geo), borrow(model), borrow(state), borrow(crowd)
    _step_all(borrow(outputs), borrow(rewards), geo, model, state, crowd, step)  # noqa: F821


def _robot_slot(
    i: int, genomes: np.ndarray, recovery: int, first: int, last: int, geo: Geometry,
    model: Model, state: State, crowd: Crowd, traj: np.ndarray, record: bool, fit: np.ndarray,
    out: np.ndarray,
) -> None:  # fmt: skip
    """Steps ``first`` to ``last - 1`` of robot ``i``'s slot in its own arena copy (see
    :func:`_slot_independent`): each step it decides, moves, senses and (from step
    ``recovery`` on) adds its reward to ``fit[i]``."""
    for step in range(first, last):
        if step == recovery:
            _evaluation_begins(i, i + 1, state)
            if OBJECTS:  # its coverage starts anew
                begin_coverage(i, i + 1, geo, state)
        controller(genomes, state, i, out)  # noqa: F821
        ch, sh = move_one(i, out[0], out[1], geo, model, state, crowd)
        sense_at(i, ch, sh, geo, model, state, crowd, False)
        if step >= recovery:
            fit[i] += reward(state, i, step - recovery)  # noqa: F821
        if record:
            _record(traj, i, step + 1 - first, state.pos)


def _slot_independent(
    lo: int, hi: int, genomes: np.ndarray, recovery: int, first: int, last: int,
    geo: Geometry, model: Model, state: State, crowd: Crowd, traj: np.ndarray, record: bool,
    fit: np.ndarray,
) -> None:  # fmt: skip
    """Steps ``first`` to ``last - 1`` of a slot of robots ``lo`` to ``hi - 1``, each in its
    own arena copy (the first ``recovery`` steps of a slot are not scored), the rewards
    added one by one to ``fit``, so that a slot run in pieces sums exactly as in one. The
    controllers' memory is cleared where the slot, and its recovery period, begin.

    Such robots never interact, so each runs its whole slot before the next one
    (:func:`_robot_slot`, a function of its own, not inlined), which does for each robot
    the same operations in the same order as a step of all the robots at a time, hence
    the same results bit for bit, from a robot's own rows only, which stay in the
    nearest cache whatever the batch's size (1.1x faster at 1024 robots than step by
    step over all of them), and threads may run disjoint ranges at once (the GIL is
    released)."""
    geo, model, state, crowd = borrow(geo), borrow(model), borrow(state), borrow(crowd)
    genomes, traj, fit = borrow(genomes), borrow(traj), borrow(fit)
    out = np.empty(2)
    _slot_begins(lo, hi, first, state, traj, record)
    for i in range(lo, hi):
        _robot_slot(  # noqa: F821
            i, genomes, recovery, first, last, geo, model, state, crowd, traj, record, fit, out
        )


def _slot_shared(
    genomes: np.ndarray, recovery: int, first: int, last: int, geo: Geometry, model: Model,
    state: State, crowd: Crowd, traj: np.ndarray, record: bool, fit: np.ndarray,
) -> None:  # fmt: skip
    """Steps ``first`` to ``last - 1`` of a slot of robots sharing one arena (each step all
    decide, all move in order, all sense), the rewards added to ``fit``."""
    geo, model, state, crowd = borrow(geo), borrow(model), borrow(state), borrow(crowd)
    genomes, traj, fit = borrow(genomes), borrow(traj), borrow(fit)
    n = state.pos.shape[0]
    outputs = np.empty((n, 2))
    out = np.empty(2)
    rewards = np.empty(n)
    _slot_begins(0, n, first, state, traj, record)
    for step in range(first, last):
        if step == recovery:
            _evaluation_begins(0, n, state)
            if OBJECTS:
                begin_coverage(0, n, geo, state)
        for i in range(n):
            controller(genomes, state, i, out)  # noqa: F821
            outputs[i, 0] = out[0]
            outputs[i, 1] = out[1]
        _step_all(outputs, rewards, geo, model, state, crowd, step - recovery)  # noqa: F821
        for i in range(n):
            if step >= recovery:
                fit[i] += rewards[i]
            if record:
                _record(traj, i, step + 1 - first, state.pos)


def _jit_copy(function: FunctionType, name: str, space: dict, cache: bool, suffix: str) -> Any:
    """``function`` compiled as ``name + suffix`` (the name its cache is kept under) with the
    globals ``space``, where it is kept as ``name``."""
    copy = FunctionType(function.__code__, space, name + suffix)
    copy.__qualname__ = name + suffix  # numba's cache tells compilations apart by name
    copy.__doc__ = function.__doc__
    space[name] = njit(cache=cache, error_model="numpy", nogil=True)(copy)
    return space[name]


# numba's disk cache notices a change of a kernel's own file only, not of senses.py whose
# functions the step compiles in: the kernels that sense carry a digest of it in their names.
SENSES_DIGEST = "_" + hashlib.sha256(Path(senses.__file__).read_bytes()).hexdigest()[:12]
sense_all = _jit_copy(_sense_all, "sense_all", globals(), True, SENSES_DIGEST)
sense_some = _jit_copy(_sense_some, "sense_some", globals(), True, SENSES_DIGEST)


class Drivers(NamedTuple):
    """The compiled entry points for one controller and one reward."""

    step_batch: Any
    slot_independent: Any
    slot_shared: Any


def compile_drivers(
    controller: Any, reward: Any, *, cache: bool, suffix: str = "", objects: bool = False
) -> Drivers:
    """The drivers with ``controller(genomes, state, i, out)`` (robot ``i``'s two outputs
    into ``out``) and ``reward(state, i, step)`` (the reward of robot ``i``'s step ``step``
    of the slot's evaluation period, 0 first; in :func:`step_batch` the steps since the
    world's reset; read from ``state``: new readings, measured speeds, pose, ``start``) plugged in, both numba-compiled functions. Each driver is compiled on its first call.
    ``cache``: keep the machine code on disk; only for functions of this package, since
    numba's cache does not notice when a hook defined elsewhere changes."""
    space = OBJECT_SPACE if objects else globals()
    namespace = dict(space, controller=controller, reward=reward)
    suffix = suffix + ("_objects" if objects else "")

    def jit(function: FunctionType, name: str, space: dict) -> Any:
        return _jit_copy(function, name, space, cache, suffix)

    jit(_robot_slot, "_robot_slot", namespace)
    jit(_step_all, "_step_all", namespace)
    return Drivers(
        step_batch=jit(_step_batch, "step_batch", namespace),
        slot_independent=jit(_slot_independent, "slot_independent", namespace),
        slot_shared=jit(_slot_shared, "slot_shared", namespace),
    )


DEFAULT_DRIVERS = compile_drivers(
    perceptron_controller, obstacle_avoidance, cache=True, suffix=SENSES_DIGEST
)
step_batch, slot_independent, slot_shared = DEFAULT_DRIVERS


@kernel
def perceptron_batch(genomes: np.ndarray, readings: np.ndarray) -> np.ndarray:
    """The outputs ``(n, 2)`` of each robot's perceptron on its readings (compiled twin)."""
    n = readings.shape[0]
    outputs = np.empty((n, 2))
    for i in range(n):
        perceptron(genomes[i], readings[i], readings.shape[1], outputs[i])
    return outputs


# The object variants (see OBJECTS): their namespace, their sensing entry points and the
# default drivers of a world with objects (each compiled on its first call).
OBJECT_SPACE = dict(globals(), OBJECTS=True)
for _name, _function in (
    ("sense_one", _sense_one),
    ("sense_at", _sense_at),
    ("move_one", _move_one),
):
    _copy = FunctionType(_function.__code__, OBJECT_SPACE, _name)
    _copy.__doc__ = _function.__doc__
    OBJECT_SPACE[_name] = inlined(_copy)
_OBJECT_SUFFIX = "_objects" + SENSES_DIGEST
sense_all_objects = _jit_copy(_sense_all, "sense_all", dict(OBJECT_SPACE), True, _OBJECT_SUFFIX)
sense_some_objects = _jit_copy(_sense_some, "sense_some", dict(OBJECT_SPACE), True, _OBJECT_SUFFIX)
OBJECT_DRIVERS = compile_drivers(
    perceptron_controller,
    obstacle_avoidance_rays,
    cache=True,
    suffix=SENSES_DIGEST,
    objects=True,
)
