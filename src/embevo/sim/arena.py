"""Arenas: wall segments, round obstacles and named start poses, loaded from TOML or ASCII.

An arena is grid-free geometry in metres: ``walls`` is a ``(W, 4)`` array of segments
``x0, y0, x1, y1`` (the outer boundary included), ``obstacles`` a ``(K, 3)`` array of discs
``x, y, r``. Two file formats (see docs/sim.md):

* TOML: ``boundary`` (a closed polyline), ``walls`` (polylines), ``obstacles`` (``[x, y, r]``),
  ``[poses]`` (``name = [x, y, heading_deg]``), optional ``name``, ``description``, ``clearance``.
* ASCII grid: header lines ``key = value`` (``cell`` in metres is required; ``name``,
  ``clearance`` and ``heading N`` in degrees are optional), then rows of ``#`` wall, ``.`` free,
  ``o`` round obstacle, ``1``-``9`` start pose. Lines starting with ``;`` are comments.

Every malformed file raises :class:`ArenaError` naming the file, the line or key, and what was
expected.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from embevo.errors import EmbevoError
from embevo.sim import items as items_format

DEFAULT_ARENA = "maze"
DEFAULT_CLEARANCE = 0.05  # metres: the paper-sim robot's radius
ASCII_OBSTACLE_FRACTION = 0.4  # an ASCII 'o' is a disc of radius 0.4 cells, centred in its cell
_TOML_KEYS = (
    "name", "description", "boundary", "walls", "obstacles", "poses", "clearance", "items",
    "lights",
)  # fmt: skip
_ASCII_CHARS = "#.o*L123456789"
_ASCII_EXPECTED = (
    "expected '#' wall, '.' free, 'o' round obstacle, '*' energy item, 'L' light,"
    " '1'-'9' start pose"
)
# ASCII header keys of the items and lights (see embevo.sim.items), by their TOML names.
_ASCII_ITEM_KEYS = {f"item_{k}": k for k in ("radius", "energy", "regrow", "seed")} | {
    "items": "random"
}
_ASCII_LIGHT_KEYS = {f"light_{k}": k for k in ("intensity", "range", "period", "on", "phase")}

# Documented limits (docs/sim.md): an arena beyond them would take minutes to load, or
# memory and numbers the simulator cannot hold.
MAX_ARENA_BYTES = 16_000_000  # an arena file
MAX_GRID_SIDE = 1000  # rows, and columns, of an ASCII grid
MAX_POINTS = 100_000  # boundary and wall points of a TOML arena
MAX_OBSTACLES = 10_000
COORDINATE_LIMIT = 1e5  # metres: |x| and |y| of every point, extent of a grid
MIN_SEGMENT = 1e-6  # metres: a shorter wall segment is a zero-length wall
HEADING_LIMIT = 360.0  # degrees
MIN_CELL = 1e-3  # metres


class ArenaError(EmbevoError):
    """A malformed arena file or an unknown arena name; the message says where and what."""


class Pose(NamedTuple):
    """A robot pose: position in metres, heading in radians (counter-clockwise from +x)."""

    x: float
    y: float
    heading: float


@dataclass(frozen=True, eq=False)
class Arena:
    """Walls, obstacles and named start poses of one world, in metres.

    ``solid_polygons`` are closed interior polylines (their inside is not free space);
    ``solid_mask`` marks the wall cells of an ASCII arena (row 0 at the top), with ``cell``
    its cell size. Both only matter for :meth:`is_free`; collisions use ``walls``.
    ``items (I, 5)`` and ``lights (L, 7)``: its energy items and light sources (columns in
    `embevo.sim.items`; robots pass over them).
    """

    name: str
    walls: np.ndarray
    obstacles: np.ndarray
    poses: list[Pose]
    pose_names: list[str]
    boundary: np.ndarray
    source: str = ""
    description: str = ""
    clearance: float = DEFAULT_CLEARANCE
    solid_polygons: list[np.ndarray] = field(default_factory=list)
    solid_mask: np.ndarray | None = None
    cell: float = 0.0
    items: np.ndarray = field(default_factory=items_format.no_items)
    lights: np.ndarray = field(default_factory=items_format.no_lights)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """The bounding box ``(xmin, ymin, xmax, ymax)`` of the outer boundary."""
        lo = self.boundary.min(axis=0)
        hi = self.boundary.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    @property
    def n_walls(self) -> int:
        """The number of wall segments."""
        return int(self.walls.shape[0])

    def pose(self, name: str | int) -> Pose:
        """The start pose called ``name`` (``arena.pose(4)`` is pose ``"4"``)."""
        key = str(name)
        if key not in self.pose_names:
            raise ArenaError(
                f"arena {self.name!r}: no pose {key!r} (expected one of {', '.join(self.pose_names)})"
            )
        return self.poses[self.pose_names.index(key)]

    def clearance_at(self, x: float, y: float) -> float:
        """The distance from point ``(x, y)`` to the nearest wall segment or obstacle edge."""
        return float(self.clearances(np.array([[x, y]], dtype=np.float64))[0])

    def clearances(self, points: np.ndarray) -> np.ndarray:
        """Distances ``(m,)`` from points ``(m, 2)`` to the nearest wall or obstacle edge."""
        xs, ys = points[:, 0], points[:, 1]
        d = np.full(len(points), math.inf)
        if self.n_walls:
            d = _points_segments_distance(xs, ys, self.walls).min(axis=1)
        if self.obstacles.shape[0]:
            o = self.obstacles
            gaps = (
                np.hypot(xs[:, None] - o[None, :, 0], ys[:, None] - o[None, :, 1]) - o[None, :, 2]
            )
            d = np.minimum(d, gaps.min(axis=1))
        return d

    def free_mask(self, points: np.ndarray, radius: float) -> np.ndarray:
        """Which of the points ``(m, 2)`` a disc of ``radius`` fits at without touching a wall.
        Each distinct point is tested once: a validation places every entry at the same few
        reference poses (tens of thousands of robots, six points)."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if len(points) > 1:  # each point as one complex number: a 1-d sort, 15x np.unique's rows
            as_complex = np.ascontiguousarray(points).view(np.complex128).reshape(-1)
            distinct, inverse = np.unique(as_complex, return_inverse=True, equal_nan=False)
            if len(distinct) < len(points):
                mask = self._free_mask(distinct.view(np.float64).reshape(-1, 2), radius)
                return mask[inverse.reshape(-1)]
        return self._free_mask(points, radius)

    def _free_mask(self, points: np.ndarray, radius: float) -> np.ndarray:
        xs, ys = points[:, 0], points[:, 1]
        ok = _points_in_polygon(xs, ys, self.boundary)
        if self.solid_mask is not None:
            xmin, _, _, ymax = self.bounds
            col = np.floor((xs - xmin) / self.cell).astype(np.int64)
            row = np.floor((ymax - ys) / self.cell).astype(np.int64)
            rows, cols = self.solid_mask.shape
            inside = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
            solid = np.ones(len(points), dtype=bool)
            solid[inside] = self.solid_mask[row[inside], col[inside]]
            ok &= ~solid
        for polygon in self.solid_polygons:
            ok &= ~_points_in_polygon(xs, ys, polygon)
        return ok & (self.clearances(points) > radius)

    def is_free(self, x: float, y: float, radius: float) -> bool:
        """Whether a disc of ``radius`` centred at ``(x, y)`` fits without touching a wall."""
        return bool(self.free_mask(np.array([[x, y]], dtype=np.float64), radius)[0])

    def random_free_pose(self, rng: np.random.Generator, radius: float) -> Pose:
        """A pose drawn uniformly over the free space for a disc of ``radius`` (rejection sampling)."""
        xmin, ymin, xmax, ymax = self.bounds
        for _ in range(100_000):
            x = float(rng.uniform(xmin, xmax))
            y = float(rng.uniform(ymin, ymax))
            heading = float(rng.uniform(-math.pi, math.pi))
            if self.is_free(x, y, radius):
                return Pose(x, y, heading)
        raise ArenaError(
            f"arena {self.name!r}: found no free space for a robot of radius {radius} m"
        )


# ---------------------------------------------------------------------------------------------
# Geometry helpers (numpy, used for validation and placement, not in the stepping kernels)


def _points_segments_distance(xs: np.ndarray, ys: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """Distances ``(m, W)`` from points to segments ``(W, 4)``."""
    ax, ay, bx, by = (segs[None, :, k] for k in range(4))
    ex, ey = bx - ax, by - ay
    len2 = ex * ex + ey * ey
    px, py = xs[:, None], ys[:, None]
    u = np.clip(((px - ax) * ex + (py - ay) * ey) / np.where(len2 > 0, len2, 1.0), 0.0, 1.0)
    return np.hypot(ax + u * ex - px, ay + u * ey - py)


def _points_in_polygon(xs: np.ndarray, ys: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd test for many points; points on an edge count as inside."""
    edges = _polyline_segments(polygon)
    on_edge = _points_segments_distance(xs, ys, edges).min(axis=1) < 1e-9
    inside = np.zeros(len(xs), dtype=bool)
    for x0, y0, x1, y1 in edges:
        if y0 == y1:
            continue
        crosses = (y0 > ys) != (y1 > ys)
        inside ^= crosses & (xs < x0 + (ys - y0) * (x1 - x0) / (y1 - y0))
    return inside | on_edge


def _point_in_polygon(x: float, y: float, polygon: np.ndarray) -> bool:
    """Even-odd test for one point; points on an edge count as inside."""
    return bool(_points_in_polygon(np.array([x]), np.array([y]), polygon)[0])


def _polyline_segments(points: np.ndarray) -> np.ndarray:
    """The segments ``(n-1, 4)`` of a polyline ``(n, 2)``."""
    return np.column_stack([points[:-1, 0], points[:-1, 1], points[1:, 0], points[1:, 1]])


# ---------------------------------------------------------------------------------------------
# Loading


def list_arenas() -> list[str]:
    """The names of the arenas shipped with embevo, sorted."""
    folder = resources.files("embevo.sim") / "arenas"
    names = {
        Path(entry.name).stem
        for entry in folder.iterdir()
        if entry.name.endswith((".toml", ".txt"))
    }
    return sorted(names)


def load_arena(name_or_path: str | Path | Arena = DEFAULT_ARENA) -> Arena:
    """An arena by shipped name (see :func:`list_arenas`) or from a ``.toml`` or ``.txt`` file."""
    if isinstance(name_or_path, Arena):
        return name_or_path
    text_name = str(name_or_path)
    path = Path(text_name)
    shown = (
        text_name if len(text_name) <= 80 else text_name[:60] + f"... ({len(text_name)} characters)"
    )
    try:
        is_file = path.suffix in (".toml", ".txt") or path.exists()
        if is_file and not path.is_file():
            if path.is_dir():
                raise ArenaError(f"{shown}: is a folder, expected an arena file (.toml or .txt)")
            raise ArenaError(f"{shown}: no such arena file")
    except OSError as error:  # a name too long for a file name, ...
        raise ArenaError(
            f"unknown arena {shown!r}: not a shipped name, nor a usable file name"
            f" ({error.strerror})"
        ) from None
    if is_file:
        return _load_file(path, display=text_name)
    folder = resources.files("embevo.sim") / "arenas"
    for suffix in (".toml", ".txt"):
        entry = folder / f"{text_name}{suffix}"
        if entry.is_file():
            return _load_text(entry.read_text(encoding="utf-8"), suffix, display=entry.name)
    raise ArenaError(
        f"unknown arena {shown!r} (expected a shipped name: {', '.join(list_arenas())};"
        " or a path to a .toml or .txt file)"
    )


def _load_file(path: Path, display: str) -> Arena:
    try:
        if path.stat().st_size > MAX_ARENA_BYTES:
            raise ArenaError(
                f"{display}: {path.stat().st_size:,} bytes, more than the limit of"
                f" {MAX_ARENA_BYTES:,} for an arena file"
            )
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as error:
        raise ArenaError(f"{display}: not UTF-8 text ({error.reason})") from None
    except OSError as error:
        raise ArenaError(f"{display}: cannot read ({error.strerror})") from None
    suffix = path.suffix if path.suffix in (".toml", ".txt") else ".txt"
    return _load_text(text, suffix, display=display)


def _load_text(text: str, suffix: str, display: str) -> Arena:
    if len(text) > MAX_ARENA_BYTES:
        raise ArenaError(
            f"{display}: {len(text):,} characters, more than the limit of {MAX_ARENA_BYTES:,}"
            " for an arena file"
        )
    return copy.deepcopy(_parsed(text, suffix, display))  # the caller's own to change


@functools.lru_cache(maxsize=4)
def _parsed(text: str, suffix: str, display: str) -> Arena:
    """The arena of a text, parsed and checked once per process: an experiment loads its
    arena for each run's plan, its worlds, its validation and its provenance (about 5 ms
    each, a tenth of the core's Python in `embevo reproduce`); a copy costs 0.1 ms."""
    if suffix == ".toml":
        return parse_toml_arena(text, display=display)
    return parse_ascii_arena(text, display=display)


# ---------------------------------------------------------------------------------------------
# TOML


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _is_coordinate(value: object) -> bool:
    return _is_number(value) and abs(value) <= COORDINATE_LIMIT


def _key_line(text: str, key: str) -> str:
    """`` (line N)`` for the first line assigning ``key`` or opening table ``[key]``, else ``''``."""
    pattern = re.compile(
        rf"^\s*(\[\[?\s*{re.escape(key)}\s*\]\]?|[\"']?{re.escape(key)}[\"']?\s*=)", re.M
    )
    match = pattern.search(text)
    if not match:
        return ""
    return f" (line {text.count(chr(10), 0, match.start()) + 1})"


class _TomlContext:
    """Formats error messages for one TOML file: file name, key, line when it can be found."""

    def __init__(self, text: str, display: str) -> None:
        self.text = text
        self.display = display

    def error(self, key: str, message: str, line_key: str | None = None) -> ArenaError:
        where = _key_line(self.text, (line_key or key).split("[")[0].split(".")[-1])
        return ArenaError(f"{self.display}: key '{key}'{where}: {message}")

    def points(self, value: object, key: str, min_points: int) -> np.ndarray:
        if not isinstance(value, list) or len(value) < min_points:
            raise self.error(
                key,
                f"expected a list of at least {min_points} points [x, y], got {_short(value)}",
            )
        for k, point in enumerate(value):
            if not (isinstance(point, list) and len(point) == 2 and all(map(_is_number, point))):
                raise self.error(
                    f"{key}[{k}]",
                    f"expected a point [x, y] of two numbers, got {_short(point)}",
                    key,
                )
            if not all(map(_is_coordinate, point)):
                raise self.error(
                    f"{key}[{k}]",
                    f"expected coordinates within +-{COORDINATE_LIMIT:g} m, got {_short(point)}",
                    key,
                )
        points = np.asarray(value, dtype=np.float64)
        lengths = np.hypot(np.diff(points[:, 0]), np.diff(points[:, 1]))
        if np.any(lengths < MIN_SEGMENT):
            k = int(np.argmax(lengths < MIN_SEGMENT))
            raise self.error(
                key,
                f"points {k} and {k + 1} ({points[k].tolist()}, {points[k + 1].tolist()}) make a"
                f" zero-length wall: expected consecutive points at least {MIN_SEGMENT:g} m apart",
            )
        return points


def _short(value: object) -> str:
    """`value` for an error message, cut short (it may be a whole array of the file)."""
    text = repr(value)
    return text if len(text) <= 80 else text[:60] + f"... ({len(text)} characters)"


def parse_toml_arena(text: str, display: str = "<arena.toml>") -> Arena:
    """An arena from the text of a TOML arena file; ``display`` names the file in errors."""
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise ArenaError(f"{display}: invalid TOML: nested too deeply") from None
    except ValueError as error:  # TOMLDecodeError, or an integer too long to convert
        message = str(error)
        match = re.search(r"\(at line (\d+), column (\d+)\)", message)
        where = f"line {match.group(1)}, column {match.group(2)}: " if match else ""
        message = re.sub(r"\s*\(at line \d+, column \d+\)", "", message)
        raise ArenaError(f"{display}: {where}invalid TOML: {message}") from None
    ctx = _TomlContext(text, display)
    for key in data:
        if key not in _TOML_KEYS:
            raise ctx.error(key, f"unknown key (expected one of: {', '.join(_TOML_KEYS)})")
    stem = Path(display).stem
    name = data.get("name", stem)
    if not isinstance(name, str) or not name:
        raise ctx.error("name", f"expected a non-empty string, got {_short(name)}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ctx.error("description", f"expected a string, got {_short(description)}")
    clearance = data.get("clearance", DEFAULT_CLEARANCE)
    if not _is_coordinate(clearance) or clearance <= 0:
        raise ctx.error(
            "clearance",
            f"expected a positive number in metres (at most {COORDINATE_LIMIT:g}), got"
            f" {_short(clearance)}",
        )
    clearance = float(clearance)

    if "boundary" not in data:
        raise ArenaError(
            f"{display}: missing key 'boundary' (expected a closed polyline [[x, y], ...])"
        )
    boundary = ctx.points(data["boundary"], "boundary", 4)
    if not np.array_equal(boundary[0], boundary[-1]):
        raise ctx.error(
            "boundary",
            f"open outer boundary: the last point {boundary[-1].tolist()} must repeat the first"
            f" {boundary[0].tolist()} to close it",
        )
    area = 0.5 * abs(
        float(np.sum(boundary[:-1, 0] * boundary[1:, 1] - boundary[1:, 0] * boundary[:-1, 1]))
    )
    if area <= 0.0:
        raise ctx.error("boundary", "expected a polygon enclosing a positive area")
    segments = [_polyline_segments(boundary)]

    walls = data.get("walls", [])
    if not isinstance(walls, list):
        raise ctx.error("walls", f"expected a list of polylines [[x, y], ...], got {_short(walls)}")
    n_points = len(data["boundary"]) + sum(len(w) if isinstance(w, list) else 1 for w in walls)
    if n_points > MAX_POINTS:
        raise ctx.error(
            "walls", f"{n_points:,} boundary and wall points, more than the limit {MAX_POINTS:,}"
        )
    solids: list[np.ndarray] = []
    for w, polyline in enumerate(walls):
        key = f"walls[{w}]"
        points = ctx.points(polyline, key, 2)
        for k, (x, y) in enumerate(points):
            if not _point_in_polygon(float(x), float(y), boundary):
                raise ctx.error(
                    f"{key}[{k}]",
                    f"wall point ({x:g}, {y:g}) is outside the bounds (the outer boundary)",
                    "walls",
                )
        if len(points) >= 4 and np.array_equal(points[0], points[-1]):
            solids.append(points)
        segments.append(_polyline_segments(points))

    obstacles_value = data.get("obstacles", [])
    if not isinstance(obstacles_value, list):
        raise ctx.error("obstacles", f"expected a list of [x, y, r], got {_short(obstacles_value)}")
    if len(obstacles_value) > MAX_OBSTACLES:
        raise ctx.error(
            "obstacles",
            f"{len(obstacles_value):,} obstacles, more than the limit {MAX_OBSTACLES:,}",
        )
    obstacles = np.zeros((len(obstacles_value), 3))
    for k, item in enumerate(obstacles_value):
        key = f"obstacles[{k}]"
        if not (isinstance(item, list) and len(item) == 3 and all(map(_is_coordinate, item))):
            raise ctx.error(
                key,
                f"expected [x, y, r] of three numbers within +-{COORDINATE_LIMIT:g} m,"
                f" got {_short(item)}",
                "obstacles",
            )
        x, y, r = (float(v) for v in item)
        if r < MIN_SEGMENT:
            raise ctx.error(key, f"expected a positive radius, got {r:g}", "obstacles")
        if not _point_in_polygon(x, y, boundary):
            raise ctx.error(
                key, f"obstacle centre ({x:g}, {y:g}) is outside the bounds", "obstacles"
            )
        obstacles[k] = (x, y, r)

    poses_value = data.get("poses")
    if poses_value is None:
        raise ArenaError(f"{display}: missing table [poses] (expected name = [x, y, heading_deg])")
    if not isinstance(poses_value, dict) or not poses_value:
        raise ctx.error("poses", "expected a table of at least one name = [x, y, heading_deg]")
    poses: list[Pose] = []
    names: list[str] = []
    if len(poses_value) > MAX_OBSTACLES:
        raise ctx.error(
            "poses", f"{len(poses_value):,} poses, more than the limit {MAX_OBSTACLES:,}"
        )
    for pose_name, value in poses_value.items():
        key = f"poses.{pose_name}"
        if not (isinstance(value, list) and len(value) == 3 and all(map(_is_number, value))):
            raise ctx.error(
                key,
                f"expected [x, y, heading_deg] of three numbers, got {_short(value)}",
                pose_name,
            )
        if abs(value[2]) > HEADING_LIMIT:
            raise ctx.error(
                key,
                f"expected a heading in degrees within +-{HEADING_LIMIT:g}, got {value[2]!r}",
                pose_name,
            )
        poses.append(Pose(float(value[0]), float(value[1]), math.radians(float(value[2]))))
        names.append(str(pose_name))

    arena = Arena(
        name=name,
        walls=np.ascontiguousarray(np.concatenate(segments), dtype=np.float64),
        obstacles=obstacles,
        poses=poses,
        pose_names=names,
        boundary=boundary,
        source=display,
        description=description,
        clearance=clearance,
        solid_polygons=solids,
    )
    for pose_name, pose in zip(names, poses, strict=True):
        problem = _pose_problem(arena, pose)
        if problem:
            raise ctx.error(f"poses.{pose_name}", problem, pose_name)
    if "items" not in data and "lights" not in data:
        return arena
    same = str  # the key shown is the key searched for its line
    items = items_format.toml_items(data.get("items", []), ctx.error, arena, same)
    lights = items_format.toml_lights(data.get("lights", []), ctx.error, arena, same)
    return dataclasses.replace(arena, items=items, lights=lights)


def _pose_problem(arena: Arena, pose: Pose) -> str:
    """Why ``pose`` is not a valid start pose of ``arena`` (empty string when it is)."""
    x, y = pose.x, pose.y
    where = f"pose at ({x:g}, {y:g})"
    if not _point_in_polygon(x, y, arena.boundary):
        return f"{where} is outside the outer boundary"
    if arena.solid_mask is not None and not arena.is_free(x, y, 0.0):
        return f"{where} is inside a wall"
    for polygon in arena.solid_polygons:
        if _point_in_polygon(x, y, polygon):
            return f"{where} is inside a wall (a closed wall polyline)"
    for ox, oy, r in arena.obstacles:
        if math.hypot(x - ox, y - oy) < r:
            return f"{where} is inside the obstacle at ({ox:g}, {oy:g})"
    gap = arena.clearance_at(x, y)
    if gap < arena.clearance:
        return (
            f"{where} overlaps a wall: it is {gap:.3g} m from the nearest wall,"
            f" expected at least the clearance {arena.clearance:g} m"
        )
    return ""


# ---------------------------------------------------------------------------------------------
# ASCII


def parse_ascii_arena(text: str, display: str = "<arena.txt>") -> Arena:
    """An arena from the text of an ASCII grid file; ``display`` names the file in errors."""
    header: dict[str, tuple[str, int]] = {}
    headings: dict[str, tuple[float, int]] = {}
    rows: list[tuple[str, int]] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith(";"):
            continue
        if not rows and "=" in line:
            key, _, value = (part.strip() for part in line.partition("="))
            heading = re.fullmatch(r"heading\s+([1-9])", key)
            if heading:
                try:
                    degrees = float(value)
                except ValueError:
                    degrees = math.nan
                if not abs(degrees) <= HEADING_LIMIT:
                    raise ArenaError(
                        f"{display}: line {number}: key '{key}': expected a heading in degrees"
                        f" within +-{HEADING_LIMIT:g}, got {_short(value)}"
                    )
                headings[heading.group(1)] = (degrees, number)
            elif key in ("name", "cell", "clearance", *_ASCII_ITEM_KEYS, *_ASCII_LIGHT_KEYS):
                header[key] = (value, number)
            else:
                raise ArenaError(
                    f"{display}: line {number}: unknown key {_short(key)} (expected one of: name,"
                    f" cell, clearance, heading N, {', '.join(_ASCII_ITEM_KEYS)},"
                    f" {', '.join(_ASCII_LIGHT_KEYS)})"
                )
            continue
        rows.append((raw.rstrip(), number))

    def number_key(key: str, default: float | None) -> float:
        if key not in header:
            if default is None:
                raise ArenaError(
                    f"{display}: missing key '{key}' (expected a header line '{key} = 0.25',"
                    " the cell size in metres)"
                )
            return default
        value, number = header[key]
        try:
            result = float(value)
        except ValueError:
            result = math.nan
        if not math.isfinite(result) or not MIN_CELL <= result <= COORDINATE_LIMIT:
            raise ArenaError(
                f"{display}: line {number}: key '{key}': expected a positive number in metres,"
                f" got {_short(value)} (from {MIN_CELL:g} to {COORDINATE_LIMIT:g})"
            )
        return result

    cell = number_key("cell", None)
    clearance = number_key("clearance", DEFAULT_CLEARANCE)
    name = header.get("name", (Path(display).stem, 0))[0]
    if not rows:
        raise ArenaError(
            f"{display}: no grid rows (expected rows of '#', '.', 'o', '*', 'L', '1'-'9')"
        )
    if len(rows) > MAX_GRID_SIDE:
        raise ArenaError(
            f"{display}: line {rows[MAX_GRID_SIDE][1]}: the grid has {len(rows):,} rows, more"
            f" than the limit {MAX_GRID_SIDE}"
        )
    width = len(rows[0][0].strip())
    if width > MAX_GRID_SIDE:
        raise ArenaError(
            f"{display}: line {rows[0][1]}: the grid has {width:,} columns, more than the"
            f" limit {MAX_GRID_SIDE}"
        )
    if max(len(rows), width) * cell > COORDINATE_LIMIT:
        raise ArenaError(
            f"{display}: the grid is {max(len(rows), width) * cell:g} m across, more than the"
            f" limit {COORDINATE_LIMIT:g} m (key 'cell')"
        )
    grid: list[str] = []
    for raw, number in rows:
        row = raw.strip()
        for column, char in enumerate(raw, start=1):
            if char not in _ASCII_CHARS and not char.isspace():
                raise ArenaError(
                    f"{display}: line {number}, column {column}: unknown character {char!r}"
                    f" ({_ASCII_EXPECTED})"
                )
        if " " in row or "\t" in row:
            column = raw.index(row) + max(row.find(" "), row.find("\t")) + 1
            raise ArenaError(
                f"{display}: line {number}, column {column}: unknown character ' '"
                f" ({_ASCII_EXPECTED})"
            )
        if len(row) != width:
            raise ArenaError(
                f"{display}: line {number}: row has {len(row)} cells, expected {width} like the"
                f" first row (line {rows[0][1]})"
            )
        grid.append(row)
    n_rows, n_cols = len(grid), width
    for r, row in enumerate(grid):
        for c, char in enumerate(row):
            on_border = r in (0, n_rows - 1) or c in (0, n_cols - 1)
            if on_border and char != "#":
                raise ArenaError(
                    f"{display}: line {rows[r][1]}, column {c + 1}: open outer boundary: border"
                    f" cell is {char!r}, expected '#' all around the grid"
                )
    mask = np.array([[char == "#" for char in row] for row in grid], dtype=bool)
    ymax = n_rows * cell

    def centre(r: int, c: int) -> tuple[float, float]:
        return (c + 0.5) * cell, ymax - (r + 0.5) * cell

    found: dict[str, tuple[int, int]] = {}
    obstacles: list[tuple[float, float, float]] = []
    marks: list[tuple[str, int, int]] = []  # items '*' and lights 'L': (char, row, column)
    for r, row in enumerate(grid):
        for c, char in enumerate(row):
            if char.isdigit():
                if char in found:
                    raise ArenaError(
                        f"{display}: line {rows[r][1]}, column {c + 1}: pose {char!r} appears twice"
                        f" (first at line {rows[found[char][0]][1]}), expected each digit once"
                    )
                found[char] = (r, c)
            elif char == "o":
                x, y = centre(r, c)
                obstacles.append((x, y, ASCII_OBSTACLE_FRACTION * cell))
            elif char in "*L":
                marks.append((char, r, c))
    if not found:
        raise ArenaError(f"{display}: no start pose (expected at least one digit '1'-'9')")
    for digit, (_, number) in headings.items():
        if digit not in found:
            raise ArenaError(
                f"{display}: line {number}: key 'heading {digit}': there is no pose {digit!r}"
                " in the grid"
            )
    names = sorted(found)
    poses = []
    for digit in names:
        x, y = centre(*found[digit])
        poses.append(Pose(x, y, math.radians(headings.get(digit, (0.0, 0))[0])))
    boundary = np.array(
        [[0.0, 0.0], [n_cols * cell, 0.0], [n_cols * cell, ymax], [0.0, ymax], [0.0, 0.0]]
    )
    arena = Arena(
        name=name,
        walls=_grid_segments(mask, cell),
        obstacles=np.array(obstacles, dtype=np.float64).reshape(-1, 3),
        poses=poses,
        pose_names=names,
        boundary=boundary,
        source=display,
        clearance=clearance,
        solid_mask=mask,
        cell=cell,
    )
    for digit, pose in zip(names, poses, strict=True):
        problem = _pose_problem(arena, pose)
        if problem:
            r, c = found[digit]
            raise ArenaError(
                f"{display}: line {rows[r][1]}, column {c + 1}: pose {digit}: {problem}"
            )
    keys = (*_ASCII_ITEM_KEYS, *_ASCII_LIGHT_KEYS)
    if not marks and not any(key in header for key in keys):
        return arena
    return _ascii_objects(arena, header, marks, [rows[r][1] for r in range(n_rows)], centre)


def _ascii_objects(
    arena: Arena, header: dict[str, tuple[str, int]], marks: list[tuple[str, int, int]],
    lines: list[int], centre: Any,
) -> Arena:  # fmt: skip
    """``arena`` with the items and lights of an ASCII grid: its ``*`` and ``L`` cells
    (``marks``: char, row, column; ``lines``: each row's line in the file) and its header."""
    display = arena.source

    def header_error(key: str, message: str) -> ArenaError:
        return ArenaError(f"{display}: line {header[key][1]}: key '{key}': {message}")

    def setting(key: str) -> Any:
        """A header value as an int, a float, or the text (refused by the checks)."""
        text = header[key][0]
        try:
            return int(text)
        except ValueError:
            pass
        try:
            return float(text)
        except ValueError:
            return text

    items_get = dict(items_format.ITEM_DEFAULTS)
    items_get.update(
        {name: setting(key) for key, name in _ASCII_ITEM_KEYS.items() if key in header}
    )
    lights_get = dict(items_format.LIGHT_DEFAULTS)
    lights_get.update(
        {name: setting(key) for key, name in _ASCII_LIGHT_KEYS.items() if key in header}
    )
    toml_key = {name: key for key, name in {**_ASCII_ITEM_KEYS, **_ASCII_LIGHT_KEYS}.items()}

    def error(key: str, message: str) -> ArenaError:
        where = key.rpartition(".")[2]
        if where.startswith("positions["):  # a '*' cell: its line and column
            char, r, c = item_marks[int(where[10:-1])]
            return ArenaError(f"{display}: line {lines[r]}, column {c + 1}: item '*': {message}")
        ascii_key = toml_key.get(where, where)
        if ascii_key in header:
            return header_error(ascii_key, message)
        return ArenaError(f"{display}: key '{ascii_key}': {message}")

    item_marks = [mark for mark in marks if mark[0] == "*"]
    table = {**items_get, "positions": [list(centre(r, c)) for _, r, c in item_marks]}
    items = items_format.toml_items(table, error, arena, str)
    rows = []
    for _, r, c in (mark for mark in marks if mark[0] == "L"):
        x, y = centre(r, c)
        rows.append(items_format.light_row(x, y, lights_get, lambda name: f"lights.{name}", error))
    if len(rows) > items_format.MAX_LIGHTS:
        raise ArenaError(
            f"{display}: {len(rows)} lights 'L', more than the limit {items_format.MAX_LIGHTS}"
        )
    lights = np.array(rows, dtype=np.float64).reshape(-1, len(items_format.LIGHT_COLUMNS))
    return dataclasses.replace(arena, items=items, lights=np.ascontiguousarray(lights))


def _grid_segments(mask: np.ndarray, cell: float) -> np.ndarray:
    """The edges between wall and free cells, merged into maximal straight segments.

    In a fixed order (horizontal edges row by row, then vertical ones column by column;
    wall above/left before wall below/right), found a row of cells at a time."""
    n_rows, n_cols = mask.shape
    ymax = n_rows * cell
    segments: list[tuple[float, float, float, float]] = []

    def runs(edge: np.ndarray) -> list[tuple[int, int]]:
        """The [start, end) index ranges where `edge` is True."""
        steps = np.diff(np.concatenate([[0], edge.astype(np.int8), [0]]))
        return list(zip(np.flatnonzero(steps == 1), np.flatnonzero(steps == -1), strict=True))

    # Horizontal edges: the line below row r (between rows r and r + 1), for both facings.
    for r in range(n_rows - 1):
        upper, lower = mask[r], mask[r + 1]
        y = ymax - (r + 1) * cell
        for edge in (upper & ~lower, lower & ~upper):
            segments.extend((int(a) * cell, y, int(b) * cell, y) for a, b in runs(edge))
    # Vertical edges: the line right of column c.
    for c in range(n_cols - 1):
        left, right = mask[:, c], mask[:, c + 1]
        x = (c + 1) * cell
        for edge in (left & ~right, right & ~left):
            segments.extend(
                (x, ymax - int(a) * cell, x, ymax - int(b) * cell) for a, b in runs(edge)
            )
    return np.array(segments, dtype=np.float64).reshape(-1, 4)
