"""BatchWorld: N robots stepped together, either each in its own arena copy or sharing one.

The state lives in numpy arrays that the compiled kernels of :mod:`embevo.sim.kernels` update
in place; Python only validates inputs and hands arrays over, once per step (:meth:`step`) or
once per evaluation slot (:meth:`run_slot`).
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import os
import tempfile
import threading
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
from numba._dispatcher import compute_fingerprint as _fingerprint

from embevo.errors import EmbevoError
from embevo.sim import kernels as K
from embevo.sim.arena import Arena, Pose, load_arena
from embevo.sim.controllers import (
    context_width,
    control_batch,
    controller_spec,
    drivers_for,
    spec_genes,
)
from embevo.sim.robot import RobotSpec, get_robot
from embevo.sim.tasks import COVERAGE_CELL, SENSES, EnergyModel, get_task

PARALLEL_MIN_ROBOTS = 8  # below this, one thread is faster than waking the thread pool
# Threads for a slot of at least this many robot-steps (robots x steps): below, handing out
# the ranges (a Python call each) costs more than the second core gives (measured in
# benchmarks/threads.py: 32 robots x 120 steps ran 0.85x one thread, 64 x 120 1.3-1.8x).
THREADS_MIN_WORK = 6000
HASH_MIN_ROBOTS = 48  # shared arenas: from this many robots on, find neighbours by a hash
# The walls' grid: cells half a reach wide, up to this many (then wider: more walls per
# cell, but a grid that stays in the cache; measured on swarms of 1024-4096 robots). Only
# the cells near each wall are tested, in batches of at most _GRID_BATCH (cell, wall) pairs.
_GRID_CELLS_CAP = 150_000
_GRID_BATCH = 1_000_000
_COVERAGE_CELLS_CAP = 1_000_000  # a coverage grid's cells: a byte per robot and cell
_CHUNKS_PER_THREAD = 8  # robot ranges per thread and slot: a slow range delays less
_GRIDS: dict[tuple, tuple] = {}  # the walls' grids built in this process (see _build_grid)
_GRIDS_KEPT = 4  # (a big arena's grid takes megabytes)
# (kernel, its arguments' numba fingerprints) -> the compiled entry (see BatchWorld._call)
_ENTRIES: dict[tuple, Any] = {}
_pool: ThreadPoolExecutor | None = None
_pool_lock = threading.Lock()


def thread_count() -> int:
    """How many threads a slot of independent robots may use: numba's setting
    (``NUMBA_NUM_THREADS``, by default the CPU count)."""
    import numba

    return max(1, int(numba.config.NUMBA_NUM_THREADS))


def _thread_pool() -> ThreadPoolExecutor:
    """One pool for every world, one thread fewer than :func:`thread_count` (the calling
    thread works too)."""
    global _pool
    workers = max(1, thread_count() - 1)
    with _pool_lock:
        if _pool is None or _pool._max_workers != workers:
            _pool = ThreadPoolExecutor(workers, thread_name_prefix="embevo-sim")
        return _pool


@contextlib.contextmanager
def compile_lock(kernel: Any) -> Iterator[None]:
    """Hold, across the processes of this machine and user, the lock of ``kernel``'s entry
    in numba's disk cache (its index file) while this process compiles it.

    Why: several processes started at once with an empty cache (a runner's workers after a
    fresh install) would each compile the same kernels (seconds of CPU each); under the lock
    the first compiles and saves each kernel, and the others load it from the cache. One
    lock a kernel, so that processes compiling different kernels do not wait for each
    other. A kernel without a disk cache, or a platform without ``fcntl``, takes no lock."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    index = getattr(
        getattr(getattr(kernel, "_cache", None), "_cache_file", None), "_index_path", None
    )
    where = index or getattr(getattr(kernel, "stats", None), "cache_path", None)
    if not where:
        yield
        return
    digest = hashlib.sha256(str(where).encode()).hexdigest()[:16]
    path = os.path.join(tempfile.gettempdir(), f"embevo-numba-{os.getuid()}-{digest}.lock")
    with open(path, "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def in_disk_cache(kernel: Any, *args: Any) -> bool:
    """Whether numba's disk cache holds ``kernel`` compiled for ``args``' types (its index
    lists their signature, for this machine and the kernel's current source): then a first
    call loads it and needs no :func:`compile_lock`. False where it cannot tell (a kernel
    without a disk cache, another numba's internals)."""
    try:
        cache = kernel._cache
        signature = tuple(kernel.typeof_pyval(a) for a in args)
        key = cache._index_key(signature, kernel.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:  # numba's private API: where it differs, lock as for a compile
        return False


def first_call(kernel: Any, *args: Any) -> Any:
    """``kernel(*args)`` in a process that has not called it with such arguments yet: under
    its :func:`compile_lock` only if it must be compiled (a cached kernel loads at once,
    without waiting for another process's compile)."""
    if in_disk_cache(kernel, *args):
        return kernel(*args)
    with compile_lock(kernel):
        return kernel(*args)


def _run_ranges(entry: Any, n_robots: int, run: tuple) -> None:
    """``entry(lo, hi, *run)`` over disjoint robot ranges on the calling thread and the
    pool's: the same compiled kernel (which releases the GIL), so threads cost no
    compilation and give the same results. Each thread takes the next range when done (no
    idle core while a slow range finishes elsewhere), and the calling thread waits only for
    ranges begun, not for a pool thread that the machine has not run yet (on a busy machine
    it may wait milliseconds for a core: the calling thread does its share meanwhile)."""
    edges = np.linspace(0, n_robots, min(n_robots, _CHUNKS_PER_THREAD * thread_count()) + 1)
    bounds = edges.astype(np.int64).tolist()
    ranges = list(zip(bounds[:-1], bounds[1:], strict=True))
    done = threading.Condition()
    state = {"next": 0, "busy": 0}
    errors: list[BaseException] = []

    def work() -> None:
        while True:
            with done:
                if state["next"] == len(ranges):
                    return
                lo, hi = ranges[state["next"]]
                state["next"] += 1
                state["busy"] += 1
            try:
                entry(lo, hi, *run)
            except BaseException as error:  # pragma: no cover - a kernel does not raise
                errors.append(error)
            finally:
                with done:
                    state["busy"] -= 1
                    done.notify_all()

    pool = _thread_pool()
    for _ in range(thread_count() - 1):
        pool.submit(work)
    work()
    with done:
        done.wait_for(lambda: state["busy"] == 0)
    if errors:  # pragma: no cover
        raise errors[0]


_default_states = np.empty(0, dtype=np.uint64)


def _default_noise_states(n: int) -> np.ndarray:
    """Robot ``i``'s default noise state for ``i < n``: the first word of
    ``SeedSequence(0).spawn(n)[i]`` (the same for any ``n``). Made once per process, as
    validations build many worlds of thousands of robots (about 10 us a robot)."""
    global _default_states
    have = len(_default_states)
    if n > have:
        more = [
            np.random.SeedSequence(0, spawn_key=(i,)).generate_state(1, dtype=np.uint64)[0]
            for i in range(have, n)
        ]
        _default_states = np.concatenate([_default_states, np.array(more, dtype=np.uint64)])
    return _default_states[:n]


def grid_layout(arena: Arena, robot: RobotSpec) -> tuple[float, float, int, int]:
    """The walls' grid of ``arena`` for ``robot``: ``(reach, cell width, columns, rows)``;
    a cell lists what lies within ``reach`` of it (the sensors' range or a move beyond the
    body). Cells half a reach wide, at most :data:`_GRID_CELLS_CAP` of them."""
    reach = robot.radius + max(max(robot.sensor_ranges), robot.v_max * robot.dt) + 1e-6
    xmin, ymin, xmax, ymax = arena.bounds
    width, height = xmax - xmin, ymax - ymin
    h = max(reach / 2.0, math.sqrt(width * height / _GRID_CELLS_CAP))
    return reach, h, max(1, math.ceil(width / h)), max(1, math.ceil(height / h))


def _segment_rect_distance(
    segs: np.ndarray, x0: np.ndarray, y0: np.ndarray, x1: np.ndarray, y1: np.ndarray
) -> np.ndarray:
    """Distances between segments ``segs (P, 4)`` and axis-aligned rectangles ``(P,)``, pair by
    pair (0 if they cross)."""
    ax, ay, bx, by = segs[:, 0], segs[:, 1], segs[:, 2], segs[:, 3]

    def point_rect(px: np.ndarray, py: np.ndarray) -> np.ndarray:
        return np.hypot(
            np.maximum(np.maximum(x0 - px, px - x1), 0.0),
            np.maximum(np.maximum(y0 - py, py - y1), 0.0),
        )

    def corner_seg(cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
        ex, ey = bx - ax, by - ay
        len2 = ex * ex + ey * ey
        u = np.clip(((cx - ax) * ex + (cy - ay) * ey) / np.where(len2 > 0, len2, 1.0), 0.0, 1.0)
        return np.hypot(ax + u * ex - cx, ay + u * ey - cy)

    d = np.minimum(point_rect(ax, ay), point_rect(bx, by))
    for cx, cy in ((x0, y0), (x1, y0), (x0, y1), (x1, y1)):
        d = np.minimum(d, corner_seg(cx, cy))
    # A segment crossing the rectangle without an endpoint inside: Liang-Barsky clip.
    ex, ey = bx - ax, by - ay
    t0 = np.zeros(d.shape)
    t1 = np.ones(d.shape)
    for p, q in ((-ex, ax - x0), (ex, x1 - ax), (-ey, ay - y0), (ey, y1 - ay)):
        with np.errstate(divide="ignore", invalid="ignore"):
            r = q / p
        parallel_out = (p == 0) & (q < 0)
        t0 = np.where((p < 0) & ~parallel_out, np.maximum(t0, r), t0)
        t1 = np.where((p > 0) & ~parallel_out, np.minimum(t1, r), t1)
        t1 = np.where(parallel_out, -1.0, t1)
    return np.where(t0 <= t1, 0.0, d)


def _candidate_cells(
    boxes: np.ndarray, reach: float, xmin: float, ymin: float, h: float, nx: int, ny: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each item's block of cells to test: its box widened by ``reach`` and one cell,
    ``(first column, first row, columns, rows)``."""
    ix0 = np.clip(np.floor((boxes[:, 0] - reach - xmin) / h).astype(np.int64) - 1, 0, nx - 1)
    ix1 = np.clip(np.floor((boxes[:, 2] + reach - xmin) / h).astype(np.int64) + 1, 0, nx - 1)
    iy0 = np.clip(np.floor((boxes[:, 1] - reach - ymin) / h).astype(np.int64) - 1, 0, ny - 1)
    iy1 = np.clip(np.floor((boxes[:, 3] + reach - ymin) / h).astype(np.int64) + 1, 0, ny - 1)
    return ix0, iy0, ix1 - ix0 + 1, iy1 - iy0 + 1


def _item_boxes(arena: Arena) -> tuple[np.ndarray, np.ndarray]:
    """The bounding boxes ``(M, 4)`` of the arena's walls and of its discs."""
    walls = arena.walls.reshape(-1, 4)
    obs = np.asarray(arena.obstacles, dtype=np.float64).reshape(-1, 3)
    wall_boxes = np.column_stack(
        [np.minimum(walls[:, 0], walls[:, 2]), np.minimum(walls[:, 1], walls[:, 3]),
         np.maximum(walls[:, 0], walls[:, 2]), np.maximum(walls[:, 1], walls[:, 3])]
    ).reshape(-1, 4)  # fmt: skip
    return wall_boxes, _disc_boxes(obs)


def grid_pairs(arena: Arena, robot: RobotSpec) -> tuple[int, int, int]:
    """What building the walls' grid of ``arena`` handles, without building it (for the
    preflight's memory estimate): ``(cells, tested, kept)``, the grid's cells, the most
    (cell, item) pairs the build tests at once (a batch), and a bound on the pairs it keeps.
    A kept cell's centre lies within ``reach`` plus half a cell's diagonal of its item: a
    stadium around a wall, a disc around an obstacle, whose cell centres number at most
    area / h^2 + perimeter / (2 h) + 1 (a convex region's lattice points, Nosarzewska's
    bound)."""
    reach, h, nx, ny = grid_layout(arena, robot)
    xmin, ymin = arena.bounds[:2]
    wall_boxes, disc_boxes = _item_boxes(arena)
    tested = kept = biggest = 0
    grow = reach + h * math.sqrt(2.0) / 2.0
    walls = arena.walls.reshape(-1, 4)
    length = np.hypot(walls[:, 2] - walls[:, 0], walls[:, 3] - walls[:, 1])
    radius = grow + np.asarray(arena.obstacles, dtype=np.float64).reshape(-1, 3)[:, 2]
    shapes = (
        (wall_boxes, 2 * grow * length + math.pi * grow**2, 2 * length + 2 * math.pi * grow),
        (disc_boxes, math.pi * radius**2, 2 * math.pi * radius),
    )
    for boxes, area, perimeter in shapes:
        _, _, wide, tall = _candidate_cells(boxes, reach, xmin, ymin, h, nx, ny)
        block = wide * tall
        tested += int(block.sum())
        biggest = max(biggest, int(block.max(initial=0)))
        kept += int(np.minimum(block, np.floor(area / h**2 + perimeter / (2 * h) + 1)).sum())
    return nx * ny, min(tested, _GRID_BATCH + biggest), kept


def _cells_near(
    boxes: np.ndarray, reach: float, xmin: float, ymin: float, h: float, nx: int, ny: int,
    near: Any,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The ``(cell, item)`` pairs of the grid whose cell is within ``reach`` of the item,
    sorted by cell then item. ``boxes (M, 4)``: each item's bounding box (only the cells
    that meet it widened by ``reach`` are tested); ``near(items, x0, y0, x1, y1)``: whether
    each pair's cell rectangle is within reach. Items go in batches of a bounded number of
    pairs, so that memory stays proportional to the pairs kept."""
    ix0, iy0, wide, tall = _candidate_cells(boxes, reach, xmin, ymin, h, nx, ny)
    counts = wide * tall
    cells, items = [], []
    first = 0
    while first < len(boxes):
        last = first + max(1, int(np.searchsorted(np.cumsum(counts[first:]), _GRID_BATCH)))
        item = np.repeat(np.arange(first, last), counts[first:last])
        offsets = np.cumsum(counts[first:last]) - counts[first:last]
        k = np.arange(len(item)) - np.repeat(offsets, counts[first:last])
        ix = ix0[item] + k % wide[item]
        iy = iy0[item] + k // wide[item]
        x0, y0 = xmin + ix * h, ymin + iy * h
        keep = near(item, x0, y0, x0 + h, y0 + h)
        cells.append((iy * nx + ix)[keep])
        items.append(item[keep])
        first = last
    cell = np.concatenate(cells) if cells else np.zeros(0, dtype=np.int64)
    item = np.concatenate(items) if items else np.zeros(0, dtype=np.int64)
    order = np.argsort(cell, kind="stable")  # items were made in order: stays so per cell
    return cell[order], item[order]


def _distinct_lists(
    n_cells: int, walls: tuple[np.ndarray, np.ndarray], discs: tuple[np.ndarray, np.ndarray]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The grid's cells sharing one table of distinct lists (most cells list nothing, and
    neighbouring cells often list the same walls): ``cell_list (cells,)`` the list of each
    cell, ``lists (L, 4)`` each list's walls ``seg_idx[lists[l, 0]:lists[l, 1]]`` and discs
    ``circ_idx[lists[l, 2]:lists[l, 3]]``, list 0 the empty one. ``walls``, ``discs``: the
    ``(cell, item)`` pairs sorted by cell then item; a cell keeps its items in that order.

    Why: a robot reads its cell's entry at random each step; 4 bytes per cell and a small
    table stay in the cache where a pair of starts per cell (16 bytes) would not."""
    (seg_cell, seg_item), (circ_cell, circ_item) = walls, discs
    n_seg = np.bincount(seg_cell, minlength=n_cells)
    n_circ = np.bincount(circ_cell, minlength=n_cells)
    seg_first = np.cumsum(n_seg) - n_seg  # each cell's first pair
    circ_first = np.cumsum(n_circ) - n_circ
    # Each cell's key: its walls, -1, its discs; cells of one key length compared as rows.
    length = n_seg + n_circ + 1
    key_first = np.cumsum(length) - length
    key = np.full(int(length.sum()), -1, dtype=np.int64)
    key[key_first[seg_cell] + np.arange(len(seg_cell)) - seg_first[seg_cell]] = seg_item
    circ_rank = np.arange(len(circ_cell)) - circ_first[circ_cell]
    key[key_first[circ_cell] + n_seg[circ_cell] + 1 + circ_rank] = circ_item
    cell_list = np.zeros(n_cells, dtype=np.int32)
    firsts = []  # the first cell of each distinct list, in list order
    for size in np.unique(length):
        cells = np.flatnonzero(length == size)
        rows = key[key_first[cells][:, None] + np.arange(size)]
        _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
        cell_list[cells] = sum(map(len, firsts)) + inverse.reshape(-1)
        firsts.append(cells[first])
    rep = np.concatenate(firsts)

    def gather(first: np.ndarray, count: np.ndarray, item: np.ndarray) -> tuple:
        counts = count[rep]
        lo = np.cumsum(counts) - counts
        pick = np.repeat(first[rep] - lo, counts) + np.arange(int(counts.sum()))
        return lo, lo + counts, item[pick].astype(np.int32)

    seg_lo, seg_hi, seg_idx = gather(seg_first, n_seg, seg_item)
    circ_lo, circ_hi, circ_idx = gather(circ_first, n_circ, circ_item)
    lists = np.ascontiguousarray(np.column_stack([seg_lo, seg_hi, circ_lo, circ_hi]), np.int32)
    return cell_list, lists, seg_idx, circ_idx


def _disc_boxes(discs: np.ndarray) -> np.ndarray:
    """The bounding boxes ``(K, 4)`` of discs ``(K, >= 3)`` (x, y, r first)."""
    x, y, r = discs[:, 0], discs[:, 1], discs[:, 2]
    return np.column_stack([x - r, y - r, x + r, y + r]).reshape(-1, 4)


def _near_discs(discs: np.ndarray, reach: float) -> Any:
    """For `_cells_near`: whether each (disc, cell rectangle) pair is within ``reach``."""

    def near(item: np.ndarray, *rect: np.ndarray) -> np.ndarray:
        x0, y0, x1, y1 = rect
        ox, oy, r = discs[item, 0], discs[item, 1], discs[item, 2]
        dx = np.maximum(np.maximum(x0 - ox, ox - x1), 0)
        dy = np.maximum(np.maximum(y0 - oy, oy - y1), 0)
        return np.hypot(dx, dy) - r <= reach

    return near


def _item_lists(items: np.ndarray, grid: tuple) -> tuple[np.ndarray, np.ndarray]:
    """The energy items' broad phase on the walls' grid (``grid``: reach, x0, y0, cell
    width, columns, rows): cell ``c`` lists ``item_idx[item_start[c]:item_start[c + 1]]``,
    the items within reach of it, in index order."""
    nx, ny = grid[4], grid[5]
    item_start = np.zeros(nx * ny + 1, dtype=np.int32)
    if not len(items):
        return item_start, np.zeros(0, dtype=np.int32)
    item_cell, item_idx = _cells_near(_disc_boxes(items), *grid, _near_discs(items, grid[0]))
    np.cumsum(np.bincount(item_cell, minlength=nx * ny), out=item_start[1:])
    return item_start, item_idx.astype(np.int32)


def _check_steps(**counts: object) -> None:
    """Each count must be an int >= 0 (a clear error naming it otherwise)."""
    for label, value in counts.items():
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
            raise EmbevoError(f"{label}: expected an int >= 0, got {value!r}")


def _is_count(value: object) -> bool:
    """Whether ``value`` is a plain Python int >= 0 (what callers pass: the quick test
    before :func:`_check_steps`, which also takes numpy's ints, or names what is wrong)."""
    return type(value) is int and value >= 0


class BatchWorld:
    """``n_robots`` robots of one spec in an arena, stepped together by compiled code.

    ``shared=False``: each robot lives in its own copy of the arena (independent runs; robots
    never see nor touch each other). ``shared=True``: all robots in one arena; they see each
    other with their sensors and collide (moves are resolved in index order within a step).
    ``noise_seeds``: one int or ``numpy.random.SeedSequence`` per robot, giving each robot its
    own noise stream, so that a robot's results never depend on its batch; by default robot
    ``i`` gets ``SeedSequence(0).spawn(n)[i]``.
    ``parallel``: how :meth:`run_slot` runs independent robots: ``None`` (default) uses
    threads for a slot of at least :data:`THREADS_MIN_WORK` robot-steps and
    :data:`PARALLEL_MIN_ROBOTS` robots (by the work's size, whatever the machine's load:
    the scheduler gives threads a larger share of busy cores too), ``True`` always uses the
    threads, ``False`` never. Results are the same either way.
    ``controller``, ``hidden``: the robots' controller, whose weights a genome holds:
    ``"perceptron"`` (default), ``"mlp"`` or ``"elman"`` with its hidden layer sizes (see
    `embevo.sim.controllers`); ``n_genes`` is its genome length.
    ``fitness``: the reward of a scored step: ``"obstacle-avoidance"`` (default), a
    ``"module:function"`` name or a compiled function of `embevo.sim.user_fitness`'s
    signature. With :meth:`step`, its ``start`` is the pose at the last :meth:`reset` (or
    :meth:`begin_evaluation`) and its ``step`` the steps since then.
    ``task``: what the robots are scored on (`embevo.sim.tasks`): a built-in name
    (``"avoid"``, the default), ``"module:Class"`` or a task object; its reward is the
    step's reward unless ``fitness`` is given.
    ``drivers``: the compiled entry points, from :func:`embevo.sim.kernels.compile_drivers`
    with another controller or reward plugged in (default: those of ``controller`` and
    ``fitness``).
    """

    def __init__(
        self,
        arena: Arena | str,
        robot: RobotSpec | str,
        n_robots: int,
        shared: bool = False,
        sensor_noise: float = 0.0,
        motor_noise: float = 0.0,
        noise_seeds: Sequence[int | np.random.SeedSequence] | None = None,
        parallel: bool | None = None,
        drivers: K.Drivers | None = None,
        controller: str = "perceptron",
        hidden: Sequence[int] | None = None,
        fitness: Any = None,
        task: Any = None,
    ) -> None:
        self.task = get_task(task)
        self.arena = load_arena(arena) if not isinstance(arena, Arena) else arena
        self.robot = get_robot(robot)
        if isinstance(n_robots, bool) or not isinstance(n_robots, int | np.integer) or n_robots < 1:
            raise EmbevoError(f"n_robots must be a positive int, got {n_robots!r}")
        for label, value in (("sensor_noise", sensor_noise), ("motor_noise", motor_noise)):
            if not (value >= 0 and math.isfinite(value)):
                raise EmbevoError(f"{label} must be a finite number >= 0, got {value!r}")
        self.n_robots = int(n_robots)
        self.shared = bool(shared)
        self.sensor_noise = float(sensor_noise)
        self.motor_noise = float(motor_noise)
        robot_spec = self.robot
        sensors = np.column_stack(
            [
                np.cos(robot_spec.sensor_angles),
                np.sin(robot_spec.sensor_angles),
                robot_spec.sensor_ranges,
            ]
        )
        self._model = K.Model(
            sensors=np.ascontiguousarray(sensors, dtype=np.float64),
            ray_cos=np.ascontiguousarray(sensors[:, 0], dtype=np.float64),
            ray_sin=np.ascontiguousarray(sensors[:, 1], dtype=np.float64),
            radius=float(robot_spec.radius),
            v_max=float(robot_spec.v_max),
            w_max=float(robot_spec.w_max),
            dt=float(robot_spec.dt),
            wheels=robot_spec.drive == "wheels",
            axle=float(robot_spec.axle),
            sensor_noise=self.sensor_noise,
            motor_noise=self.motor_noise,
            skin=K.SKIN,
        )
        senses = self._senses_model()
        objects = senses["stepped"] or senses["extra"]
        self._objects, self._stepped = objects, senses["stepped"]
        self._geo, geo_objects = self._build_grid()
        if objects:  # the wide bundles of a world with objects (see embevo.sim.kernels)
            self._model = K.ModelObjects(**self._model._asdict(), **senses)
            self._geo = K.GeometryObjects(**self._geo._asdict(), **geo_objects)
        self._spec = controller_spec(controller, robot_spec.n_sensors, robot_spec.n_outputs, hidden)
        self.controller = controller
        self.n_genes = spec_genes(self._spec)
        self._state = K.State(
            pos=np.zeros((self.n_robots, 3)),
            readings=np.ones((self.n_robots, robot_spec.n_sensors)),
            speeds=np.zeros((self.n_robots, 2)),
            rng=np.zeros(self.n_robots, dtype=np.uint64),
            start=np.zeros((self.n_robots, 3)),
            memory=np.zeros((self.n_robots, context_width(self._spec))),
        )
        if objects:
            n, cells = self.n_robots, geo_objects["cov_nx"] * geo_objects["cov_ny"]
            self._state = K.StateObjects(
                **self._state._asdict(),
                rays=robot_spec.n_rays,
                clock=np.zeros(n, dtype=np.int64),
                energy=np.full(n, self._initial_energy),
                gained=np.zeros(n),
                light=np.zeros(n),
                fresh=np.zeros(n),
                item_back=np.zeros(
                    (1 if self.shared else n, self.arena.items.shape[0]), dtype=np.int64
                ),
                visited=np.zeros((n, cells), dtype=np.uint8),
            )
        self.seed_noise(noise_seeds)
        self._crowd = self._build_crowd()
        self._rewards = np.zeros(self.n_robots)
        self._genome_shape = (self.n_robots, self.n_genes)
        self._no_traj = np.zeros((1, 1, 3))
        self._is_reset = False
        self._steps = 0  # step(): steps since the last reset, the reward's `step`
        reward = None if fitness is not None else self.task.reward
        if drivers is None:
            drivers = drivers_for(self._spec, fitness, reward, objects)
        self._drivers = drivers
        # The slot kernel and the bundles, looked up once: a 1-robot slot's Python side costs
        # about 2 us, a tenth of the slot.
        self._slot_kernel = drivers.slot_shared if self.shared else drivers.slot_independent
        self._bundle_args = (self._geo, self._model, self._state, self._crowd)
        self._sense_all = K.sense_all_objects if objects else K.sense_all
        self._sense_some = K.sense_some_objects if objects else K.sense_some
        self.parallel = parallel
        self._entries: dict[Any, Any] = {}  # kernel -> its compiled entry (see _call)

    # -- set-up --------------------------------------------------------------------------------

    def _build_grid(self) -> tuple[K.Geometry, dict[str, Any]]:
        """The broad phase: per grid cell, the walls and obstacles within reach of the cell;
        and the fields of a world with objects (`K.GeometryObjects`): its energy items,
        listed per cell of the same grid, its lights and its coverage grid.

        The same arena, robot and coverage give the same grid (which no kernel writes):
        it is built once per process and shared (a validation or a batch of runs builds a
        world per batch of robots; the build took some 2-4 ms)."""
        arena = self.arena
        layout = grid_layout(arena, self.robot)  # all the grid takes of the robot
        coverage = self._coverage_grid()
        _, h, nx, ny = layout
        self.grid_cell, self.grid_shape = h, (ny, nx)
        key = (
            *(np.ascontiguousarray(a).tobytes() for a in (arena.walls, arena.obstacles,
              arena.items, arena.lights)),
            arena.bounds, layout, coverage,
        )  # fmt: skip
        built = _GRIDS.get(key)
        if built is None:
            built = self._new_grid(layout, coverage)
            if len(_GRIDS) >= _GRIDS_KEPT:
                _GRIDS.clear()
            _GRIDS[key] = built
        return built

    def _new_grid(
        self, layout: tuple[float, float, int, int], coverage: tuple[float, int, int]
    ) -> tuple[K.Geometry, dict[str, Any]]:
        """:meth:`_build_grid`'s grid on ``layout`` (:func:`grid_layout`) and ``coverage``
        (:meth:`_coverage_grid`), built."""
        walls = self.arena.walls
        ex, ey = walls[:, 2] - walls[:, 0], walls[:, 3] - walls[:, 1]
        length = np.hypot(ex, ey)
        segs = np.ascontiguousarray(
            np.column_stack([walls[:, 0], walls[:, 1], ex, ey, -ey / length, ex / length, length]),
            dtype=np.float64,
        ).reshape(-1, 7)
        obs = np.ascontiguousarray(self.arena.obstacles, dtype=np.float64).reshape(-1, 3)
        reach, h, nx, ny = layout
        xmin, ymin = self.arena.bounds[:2]
        wall_boxes, disc_boxes = _item_boxes(self.arena)

        def near_wall(item: np.ndarray, *rect: np.ndarray) -> np.ndarray:
            return _segment_rect_distance(walls[item], *rect) <= reach

        grid = (reach, float(xmin), float(ymin), h, nx, ny)
        walls_near = _cells_near(wall_boxes, *grid, near_wall)
        discs_near = _cells_near(disc_boxes, *grid, _near_discs(obs, reach))
        cell_list, lists, seg_idx, circ_idx = _distinct_lists(nx * ny, walls_near, discs_near)
        items = np.ascontiguousarray(self.arena.items, dtype=np.float64).reshape(-1, 5)
        item_start, item_idx = _item_lists(items, grid)
        cov_h, cov_nx, cov_ny = coverage
        geo = K.Geometry(
            segs=segs,
            circs=obs,
            cell_list=cell_list,
            lists=lists,
            seg_idx=seg_idx,
            circ_idx=circ_idx,
            x0=float(xmin),
            y0=float(ymin),
            inv_h=1.0 / h,
            nx=int(nx),
            ny=int(ny),
        )
        return geo, {
            "items": items,
            "item_start": item_start,
            "item_idx": item_idx,
            "lights": np.ascontiguousarray(self.arena.lights, dtype=np.float64).reshape(-1, 7),
            "cov_inv_h": 1.0 / cov_h,
            "cov_nx": int(cov_nx),
            "cov_ny": int(cov_ny),
        }

    def _coverage_grid(self) -> tuple[float, int, int]:
        """The coverage grid: ``(cell width, columns, rows)``, no cells without coverage."""
        cov_h = float(getattr(self.task, "coverage_cell", COVERAGE_CELL))
        if not (math.isfinite(cov_h) and cov_h > 0):
            raise EmbevoError(
                f"task {self.task.name!r}: coverage_cell: expected metres > 0, got {cov_h!r}"
            )
        if not self._coverage:
            return cov_h, 0, 0
        xmin, ymin, xmax, ymax = self.arena.bounds
        cov_nx = max(1, math.ceil((xmax - xmin) / cov_h))
        cov_ny = max(1, math.ceil((ymax - ymin) / cov_h))
        if cov_nx * cov_ny > _COVERAGE_CELLS_CAP:
            raise EmbevoError(
                f"task {self.task.name!r}: coverage_cell {cov_h:g} m makes {cov_nx * cov_ny:,}"
                f" cells in arena {self.arena.name!r}, expected at most {_COVERAGE_CELLS_CAP:,}"
            )
        return cov_h, cov_nx, cov_ny

    def _senses_model(self) -> dict[str, Any]:
        """The robot model's fields for the world's objects and the extra senses (see
        `embevo.sim.senses`): which the robot has, where they are in its readings, and the
        task's energy model."""
        robot, task, arena = self.robot, self.task, self.arena
        senses = set(getattr(task, "senses", ()))
        unknown = senses - set(SENSES)
        if unknown:
            raise EmbevoError(
                f"task {task.name!r}: senses: unknown {sorted(unknown)} (expected some of"
                f" {', '.join(SENSES)})"
            )
        energy = getattr(task, "energy", None)
        if energy is None and "energy" in senses:
            energy = EnergyModel()
        self._energy_model = energy
        self._initial_energy = 1.0 if energy is None else float(energy.initial)
        self._coverage = robot.ground_sense or "coverage" in senses
        columns = robot.columns
        angles = np.asarray(robot.light_angles, dtype=np.float64)
        has_objects = arena.items.shape[0] > 0 or arena.lights.shape[0] > 0
        return {
            "stepped": bool(has_objects or energy is not None or self._coverage),
            "extra": bool(robot.senses or arena.lights.shape[0] > 0),
            "item_rays": robot.item_rays,
            "light_cos": np.ascontiguousarray(np.cos(angles)),
            "light_sin": np.ascontiguousarray(np.sin(angles)),
            "light_col": columns.get("light", -1),
            "energy_col": columns.get("energy", -1),
            "ground_col": columns.get("ground", -1),
            "energy_on": energy is not None,
            "e_max": 1.0 if energy is None else float(energy.maximum),
            "cost_step": 0.0 if energy is None else float(energy.cost_step),
            "cost_speed": 0.0 if energy is None else float(energy.cost_speed),
        }

    def _build_crowd(self) -> K.Crowd:
        """Shared arenas: the robots' cell list, its cells as wide as the widest neighbour
        search (so a search reads at most 3 x 3 cells) and never many more than robots."""
        robot = self.robot
        reach = max(
            2.0 * robot.radius + max(robot.sensor_ranges),
            2.0 * (robot.radius + robot.v_max * robot.dt),
        )
        xmin, ymin, xmax, ymax = self.arena.bounds
        width, height = xmax - xmin, ymax - ymin
        h = max(reach, math.sqrt(width * height / (4 * self.n_robots + 16)))
        nx = max(1, math.ceil(width / h))
        ny = max(1, math.ceil(height / h))
        hashed = self.shared and self.n_robots >= HASH_MIN_ROBOTS
        cells = nx * ny if hashed else 0
        return K.Crowd(
            shared=self.shared,
            hashed=hashed,
            x0=float(xmin),
            y0=float(ymin),
            inv_h=1.0 / h,
            nx=int(nx),
            ny=int(ny),
            cell_start=np.zeros(cells + 1, dtype=np.int32),
            cell_items=np.zeros(self.n_robots if hashed else 0, dtype=np.int32),
            near=np.zeros(self.n_robots if self.shared else 0, dtype=np.int32),
            around=np.zeros((self.n_robots if self.shared else 0, 1 + K.AROUND), np.int32),
            seen=np.full((self.n_robots, 5), -1, dtype=np.int32),
        )

    @property
    def mean_walls_per_cell(self) -> float:
        """How many walls a step tests on average (the broad phase's effect)."""
        geo = self._geo
        return float(np.mean(geo.lists[geo.cell_list, 1] - geo.lists[geo.cell_list, 0]))

    def seed_noise(
        self,
        noise_seeds: Sequence[int | np.random.SeedSequence] | None,
        robots: Sequence[int] | None = None,
    ) -> None:
        """(Re)start the per-robot noise streams from one seed per robot (``robots``: of
        those robots only, one seed each)."""
        chosen = np.arange(self.n_robots) if robots is None else [int(i) for i in robots]
        if robots is not None and any(not 0 <= i < self.n_robots for i in chosen):
            raise EmbevoError(f"robots: expected indices in 0..{self.n_robots - 1}, got {robots!r}")
        if noise_seeds is None:
            self._state.rng[chosen] = _default_noise_states(self.n_robots)[chosen]
            return
        if len(noise_seeds) != len(chosen):
            raise EmbevoError(
                f"noise_seeds: expected {len(chosen)} seeds (one per robot), got {len(noise_seeds)}"
            )
        seqs = []
        for k, seed in enumerate(noise_seeds):
            if isinstance(seed, np.random.SeedSequence):
                seqs.append(seed)
            elif isinstance(seed, int | np.integer) and not isinstance(seed, bool) and seed >= 0:
                seqs.append(np.random.SeedSequence(int(seed)))
            else:
                raise EmbevoError(
                    f"noise_seeds[{k}]: expected an int >= 0 or a numpy SeedSequence, got {seed!r}"
                )
        for i, seq in zip(chosen, seqs, strict=True):
            self._state.rng[i] = seq.generate_state(1, dtype=np.uint64)[0]

    # -- state ---------------------------------------------------------------------------------

    @property
    def poses(self) -> np.ndarray:
        """A copy of the poses ``(n, 3)``: x, y in metres, heading in radians."""
        return self._state.pos.copy()

    @property
    def readings(self) -> np.ndarray:
        """A copy of the current observation ``(n, S)``: the readings at the current poses."""
        return self._state.readings.copy()

    @property
    def energy(self) -> np.ndarray:
        """A copy of the robots' energy levels ``(n,)`` (see `embevo.sim.tasks.EnergyModel`;
        without an energy model every robot stays at 1). Assign ``(n,)`` numbers from 0 to
        the model's maximum to change them (a swarm's exchange rule gives energy so)."""
        if not self._objects:
            return np.ones(self.n_robots)
        return self._state.energy.copy()

    @energy.setter
    def energy(self, values: np.ndarray) -> None:
        array = np.asarray(values, dtype=np.float64)
        top = self._energy_model.maximum if self._energy_model is not None else 1.0
        if array.shape != (self.n_robots,) or not np.all((array >= 0) & (array <= top)):
            raise EmbevoError(
                f"energy: expected {self.n_robots} numbers from 0 to the maximum {top:g},"
                f" got {values!r}"
            )
        if self._energy_model is None and not np.all(array == self.energy):
            raise EmbevoError(f"energy: task {self.task.name!r} has no energy model")
        if self._objects:
            self._state.energy[:] = array

    @property
    def alive(self) -> np.ndarray:
        """Which robots ``(n,)`` have energy left (a robot at zero energy stops)."""
        return self.energy > 0.0

    @property
    def energy_model(self) -> EnergyModel | None:
        """The task's energy model (None: robots never run out)."""
        return self._energy_model

    def item_present(self, robot: int = 0) -> np.ndarray:
        """Which of the arena's items ``(I,)`` are there now in the arena copy of robot
        ``robot`` (robots sharing an arena: the one arena, whatever ``robot``)."""
        if not 0 <= int(robot) < self.n_robots:
            raise EmbevoError(f"robot: expected an index in 0..{self.n_robots - 1}, got {robot!r}")
        st = self._state
        if not self._objects:
            return np.zeros(0, dtype=bool)
        copy = 0 if self.shared else int(robot)
        return st.clock[int(robot)] >= st.item_back[copy]

    def restore_items(self, robots: Sequence[int] | np.ndarray | None = None) -> None:
        """Every eaten energy item of the arena copies of ``robots`` (None: all) grows back
        at once; robots in a shared arena have one set of items, restored for all."""
        if not self._objects:
            return
        back = self._state.item_back
        if self.shared or robots is None:
            back[:] = 0
            return
        index = np.asarray(robots, dtype=np.int64).reshape(-1)
        if np.any((index < 0) | (index >= self.n_robots)):
            raise EmbevoError(f"robots: expected indices in 0..{self.n_robots - 1}, got {robots!r}")
        back[index] = 0

    # What moves as the robots move, by the names `get_state` gives them.
    _STATE = {"poses": "pos", "readings": "readings", "speeds": "speeds", "noise": "rng"}
    # ... and, in a world with objects, energy or coverage (``Model.stepped``), also this.
    _OBJECT_STATE = {
        "clock": "clock", "energy": "energy", "gained": "gained", "light": "light",
        "fresh": "fresh", "items": "item_back", "visited": "visited",
    }  # fmt: skip

    def _state_keys(self) -> dict[str, str]:
        return {**self._STATE, **self._OBJECT_STATE} if self._stepped else self._STATE

    def get_state(self) -> dict[str, np.ndarray]:
        """A copy of all that changes from step to step (poses, current readings, last
        speeds, noise generators), for `set_state`: a world set back to a state it had goes
        on exactly as it did from there (hardware in the loop rewinds so after a board reset).

        A world with energy items, lights, an energy model or coverage also gives, per
        robot, ``clock`` (steps since its reset), ``energy``, ``gained`` (its last step's
        meal), ``light`` (at its centre), ``fresh`` and ``visited`` (its coverage), and
        ``items``: per arena copy (one per robot; robots sharing an arena: one row for the
        arena) the clock at which each item is back. So the shared arena's eaten items are
        in ``get_state`` too (no other call is needed)."""
        return {key: getattr(self._state, name).copy() for key, name in self._state_keys().items()}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Put the world back into a state from `get_state`."""
        keys = self._state_keys()
        if set(state) != set(keys):
            raise EmbevoError(f"world state: expected the keys {sorted(keys)}, got {sorted(state)}")
        for key, name in keys.items():
            value = np.asarray(state[key])
            target = getattr(self._state, name)
            if value.shape != target.shape:
                raise EmbevoError(
                    f"world state '{key}': expected shape {target.shape}, got {value.shape}"
                )
            target[...] = value

    def _free_poses(self, poses: Any, n: int) -> np.ndarray:
        """``poses`` as an ``(n, 3)`` float array, headings in (-pi, pi], each checked free."""
        try:
            array = np.array(poses, dtype=np.float64)
        except (TypeError, ValueError):
            raise EmbevoError(
                "poses: expected an (n, 3) array of x, y, heading or a list of Pose"
            ) from None
        if array.shape != (n, 3):
            raise EmbevoError(f"poses: expected shape ({n}, 3), got {array.shape}")
        if not np.all(np.isfinite(array)):
            raise EmbevoError("poses: expected finite numbers")
        array[:, 2] = np.remainder(array[:, 2] + math.pi, 2 * math.pi) - math.pi
        radius = self.robot.radius
        free = self.arena.free_mask(array[:, :2], radius - 1e-9)
        if not free.all():
            i = int(np.argmin(free))
            x, y = array[i, :2]
            raise EmbevoError(
                f"poses[{i}]: ({x:g}, {y:g}) is not free space in arena {self.arena.name!r}"
                f" for a robot of radius {radius} m"
            )
        return array

    def reset(self, poses: np.ndarray | Sequence[Pose] | Sequence[Sequence[float]]) -> np.ndarray:
        """Place the robots (``(n, 3)`` x, y, heading in radians, or Poses); return the readings."""
        array = self._free_poses(poses, self.n_robots)
        radius = self.robot.radius
        if self.shared and self.n_robots > 1:
            diff = array[:, None, :2] - array[None, :, :2]
            dist = np.hypot(diff[..., 0], diff[..., 1]) + np.eye(self.n_robots) * 1e9
            i, j = np.unravel_index(np.argmin(dist), dist.shape)
            if dist[i, j] < 2 * radius:
                raise EmbevoError(
                    f"poses[{i}] and poses[{j}] overlap: {dist[i, j]:.3g} m apart, robots of"
                    f" radius {radius} m need {2 * radius:g} m in a shared arena"
                )
        self._state.pos[:] = array
        self._restart_objects(np.arange(self.n_robots))
        self.task.reset(self, None)
        self._call(self._sense_all, *self._bundles())
        self._state.speeds[:] = 0.0
        self._is_reset = True
        self.begin_evaluation()
        self.reset_controllers()
        return self._state.readings.copy()

    def reset_robots(
        self, robots: Sequence[int] | np.ndarray, poses: np.ndarray | Sequence[Pose]
    ) -> np.ndarray:
        """Place only the robots ``robots`` (distinct indices) at ``poses`` (``(k, 3)`` or
        Poses), as :meth:`reset` places all, and return their readings ``(k, S)``; the
        others, their noise streams included, go on untouched. Robots in their own arena
        copies only (a vector env resets some of its robots so; the step counter of
        :meth:`step`'s rewards is the world's, from its last :meth:`reset`)."""
        self._require_reset()
        if self.shared:
            raise EmbevoError("reset_robots: robots sharing an arena are reset together (reset)")
        index = np.asarray(robots)
        if (
            index.ndim != 1
            or not np.issubdtype(index.dtype, np.integer)
            or np.any((index < 0) | (index >= self.n_robots))
            or len(np.unique(index)) != len(index)
        ):
            raise EmbevoError(
                f"robots: expected distinct indices in 0..{self.n_robots - 1}, got {robots!r}"
            )
        index = np.ascontiguousarray(index, dtype=np.int64)
        st = self._state
        st.pos[index] = self._free_poses(poses, len(index))
        st.speeds[index] = 0.0
        st.start[index] = st.pos[index]
        st.memory[index] = 0.0
        self._restart_objects(index)
        self.task.reset(self, index)
        self._call(self._sense_some, index, *self._bundles())
        for i in index.tolist() if self._coverage else ():
            self._call(K.begin_coverage, i, i + 1, self._geo, st)
        return st.readings[index]

    def _bundles(self) -> tuple[K.Geometry, K.Model, K.State, K.Crowd]:
        """What every kernel takes: the arena, the robot model, the state, the crowd."""
        return self._bundle_args

    def _require_reset(self) -> None:
        if not self._is_reset:
            raise EmbevoError("BatchWorld: call reset(poses) before stepping")

    def step(self, outputs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Move every robot by its two outputs in [-1, 1] (``(n, 2)``) for one dt.

        Returns the new readings ``(n, S)``, the measured normalised speeds ``(n, 2)``
        (``|v| / v_max``, ``|w| / w_max`` of the move actually made) and the rewards ``(n,)``
        (the obstacle-avoidance fitness of this step).
        """
        self._require_reset()
        out = np.asarray(outputs, dtype=np.float64)
        if out.shape != (self.n_robots, 2):
            raise EmbevoError(f"outputs: expected shape ({self.n_robots}, 2), got {out.shape}")
        if not np.all(np.isfinite(out)):
            raise EmbevoError("outputs: expected finite numbers in [-1, 1]")
        out = np.ascontiguousarray(np.clip(out, -1.0, 1.0))
        self._call(self._drivers.step_batch, out, self._rewards, *self._bundles(), self._steps)
        self._steps += 1
        st = self._state
        return st.readings.copy(), st.speeds.copy(), self._rewards.copy()

    def run_slot(
        self,
        genomes: np.ndarray,
        recovery_steps: int,
        evaluation_steps: int,
        trajectory: bool = False,
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Run one evaluation slot in compiled code, each robot driven by its own genome.

        Every robot continues from where it is for ``recovery_steps`` (unscored) then
        ``evaluation_steps`` (scored) steps; returns the fitness ``(n,)`` (the sum of the
        evaluation steps' rewards) and, with ``trajectory=True``, also the poses
        ``(n, steps + 1, 3)`` from the start pose on. :meth:`run_slot_part` runs a slot in
        pieces with exactly the same results.
        """
        if not self._is_reset:
            self._require_reset()
        g = self._genomes(genomes)
        if not (_is_count(recovery_steps) and _is_count(evaluation_steps)):
            _check_steps(recovery_steps=recovery_steps, evaluation_steps=evaluation_steps)
            recovery_steps, evaluation_steps = int(recovery_steps), int(evaluation_steps)
        fit = np.zeros(self.n_robots)  # the caller's: the kernel's sums are returned as they are
        return self._slot(g, recovery_steps, 0, recovery_steps + evaluation_steps, trajectory, fit)

    def run_slot_part(
        self,
        genomes: np.ndarray,
        recovery_steps: int,
        start: int,
        stop: int,
        fitness: np.ndarray,
        trajectory: bool = False,
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Steps ``start`` to ``stop - 1`` of a slot whose first ``recovery_steps`` steps are
        not scored: returns ``fitness`` (the sums so far, ``(n,)``) plus this part's rewards,
        added one by one, and with ``trajectory=True`` the poses ``(n, stop - start + 1, 3)``.
        A slot run in pieces (``0..a``, ``a..b``, ..., each from the last one's fitness, the
        world untouched between them) ends bit-identical to :meth:`run_slot`, so a long
        slot can stop between pieces (Ctrl-C) and go on.
        """
        self._require_reset()
        g = self._genomes(genomes)
        if not (_is_count(recovery_steps) and _is_count(start) and _is_count(stop)):
            _check_steps(recovery_steps=recovery_steps, start=start, stop=stop)
        if stop < start:
            raise EmbevoError(f"stop: expected at least start = {start}, got {stop!r}")
        sums = np.array(fitness, dtype=np.float64)  # a copy, C-contiguous: the kernel's sums
        if sums.shape != (self.n_robots,) or not np.all(np.isfinite(sums)):
            raise EmbevoError(f"fitness: expected {self.n_robots} finite numbers, got {fitness!r}")
        return self._slot(g, int(recovery_steps), int(start), int(stop), trajectory, sums)

    def _slot(
        self, g: np.ndarray, recovery_steps: int, start: int, stop: int, trajectory: bool,
        fit: np.ndarray,
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """Steps ``start`` to ``stop - 1`` of a slot (checked arguments), the rewards added
        to ``fit`` (a new array, returned): :meth:`run_slot_part`'s result."""
        traj = np.empty((self.n_robots, stop - start + 1, 3)) if trajectory else self._no_traj
        run = (g, recovery_steps, start, stop, *self._bundle_args, traj, bool(trajectory), fit)
        kernel = self._slot_kernel
        if self.shared:
            self._call(kernel, *run)
        elif self._use_threads(stop - start) and kernel in self._entries:  # compiled already
            _run_ranges(self._entries[kernel], self.n_robots, run)
        else:
            self._call(kernel, 0, self.n_robots, *run)
        return (fit, traj) if trajectory else fit

    def _call(self, kernel: Any, *args: Any) -> None:
        """``kernel(*args)``, through the compiled code's own entry after the first call.

        Why: numba's dispatcher finds the machine code for the arguments' types at every
        call, about a microsecond for each bundle (a named tuple), 3.5 us a call, a fifth of
        a 1-robot slot. A world hands a kernel arguments of the same types every time (its
        own arrays, C-contiguous writable float64 genomes, Python ints and bools), so the
        entry the dispatcher chose the first time (after compiling, with its checks) is
        kept and called directly; if numba lists no such entry, the dispatcher stays. The
        entries are also kept per process under numba's fingerprint of the arguments' types,
        so that a new world of the same types skips the look-up (some 0.3 ms a world)."""
        entry = self._entries.get(kernel)
        if entry is not None:
            entry(*args)
            return
        try:  # numba's own key of the arguments' types (what its dispatcher looks up)
            key: tuple | None = (kernel, *map(_fingerprint, args))
        except (TypeError, ValueError):  # pragma: no cover - an argument numba cannot key
            key = None
        entry = _ENTRIES.get(key) if key is not None else None
        if entry is not None:  # another world of the same types found it: no look-up
            entry(*args)
            self._entries[kernel] = entry
            return
        first_call(kernel, *args)
        try:
            signature = tuple(kernel.typeof_pyval(a) for a in args)
            entry = kernel.overloads[signature].entry_point
        except (KeyError, AttributeError):  # pragma: no cover - another numba
            entry = kernel
        self._entries[kernel] = entry
        if key is not None:
            _ENTRIES[key] = entry

    def _use_threads(self, steps: int) -> bool:
        """Whether a slot of ``steps`` steps runs on the threads (see ``parallel`` in the
        class doc)."""
        if self.shared:
            return False
        if self.parallel is not None:
            return self.parallel
        return (
            self.n_robots >= PARALLEL_MIN_ROBOTS
            and self.n_robots * steps >= THREADS_MIN_WORK
            and thread_count() >= 2
        )

    def _genomes(self, genomes: np.ndarray) -> np.ndarray:
        """``genomes`` as C-contiguous writable float64 (one numba type), of this world's
        shape (an error naming the shape otherwise)."""
        if type(genomes) is np.ndarray and genomes.shape == self._genome_shape:  # the usual
            flags = genomes.flags
            if genomes.dtype == np.float64 and flags.c_contiguous and flags.writeable:
                return genomes
        g = np.require(genomes, dtype=np.float64, requirements=["C", "W"])
        if g.shape != self._genome_shape:
            raise EmbevoError(
                f"genomes: expected shape ({self.n_robots}, {self.n_genes}) for the"
                f" {self.controller} of robot {self.robot.name!r}, got {g.shape}"
            )
        return g

    def perceptron_outputs(self, genomes: np.ndarray) -> np.ndarray:
        """The compiled perceptron's outputs ``(n, 2)`` for the current readings."""
        if self.controller != "perceptron":
            raise EmbevoError(f"perceptron_outputs: this world's controller is {self.controller}")
        return K.perceptron_batch(self._genomes(genomes), self._state.readings)

    def controller_outputs(self, genomes: np.ndarray) -> np.ndarray:
        """The controller's outputs ``(n, 2)`` for the current readings, step by step: an
        Elman network's context goes on from the last call (see `reset_controllers`)."""
        return control_batch(
            self._genomes(genomes), self._state.readings, self._spec, self._state.memory
        )

    def begin_evaluation(self) -> None:
        """For :meth:`step`'s rewards: an evaluation period starts now (the fitness's
        ``start`` is the current poses, its ``step`` counts from 0 again, coverage starts
        anew)."""
        self._state.start[:] = self._state.pos
        self._steps = 0
        if self._coverage:
            self._call(K.begin_coverage, 0, self.n_robots, self._geo, self._state)

    def _restart_objects(self, robots: np.ndarray) -> None:
        """The robots ``robots`` start afresh: clock 0, initial energy, nothing gained,
        no coverage (their items are the task's `reset`)."""
        st = self._state
        if not self._objects:
            return
        st.clock[robots] = 0
        st.energy[robots] = self._initial_energy
        st.gained[robots] = 0.0
        st.light[robots] = 0.0
        st.fresh[robots] = 0.0
        st.visited[robots] = 0

    def reset_controllers(self) -> None:
        """Clear the controllers' state (an Elman network's context) for `controller_outputs`."""
        self._state.memory[:] = 0.0
