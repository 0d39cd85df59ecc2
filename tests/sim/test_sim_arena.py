"""Arena loading: shipped arenas, both file formats, and every malformed-file error."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from embevo.errors import EmbevoError
from embevo.sim import Arena, ArenaError, Pose, list_arenas, load_arena

GOOD_TOML = """\
name = "box"
boundary = [[0, 0], [2, 0], [2, 2], [0, 2], [0, 0]]
walls = [[[1.0, 0.0], [1.0, 1.2]]]
obstacles = [[1.5, 1.5, 0.1]]
[poses]
a = [0.5, 0.5, 90]
b = [1.5, 0.5, -45.0]
"""

GOOD_ASCII = """\
; a small grid
cell = 0.5
heading 2 = 90
#######
#1....#
#.##..#
#..o.2#
#######
"""


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_shipped_arenas_load_and_the_maze_has_six_reference_poses() -> None:
    names = list_arenas()
    assert {"maze", "open"} <= set(names) and len(names) >= 4
    for name in names:
        arena = load_arena(name)
        assert isinstance(arena, Arena) and arena.name == name
        assert arena.walls.shape[1] == 4 and arena.walls.dtype == np.float64
        assert arena.poses and len(arena.poses) == len(arena.pose_names)
    maze = load_arena()
    assert maze.name == "maze"
    assert maze.pose_names == ["1", "2", "3", "4", "5", "6"]
    assert 20 <= maze.n_walls <= 60
    # Pose 4 is unlike the rest: much less room around it than any other pose.
    gaps = {
        n: maze.clearance_at(p.x, p.y) for n, p in zip(maze.pose_names, maze.poses, strict=True)
    }
    assert gaps["4"] < 0.5 * min(g for n, g in gaps.items() if n != "4")


def test_toml_arena_parses_walls_degrees_and_file_order(tmp_path: Path) -> None:
    arena = load_arena(write(tmp_path, "box.toml", GOOD_TOML))
    assert arena.name == "box" and arena.n_walls == 5
    assert arena.pose_names == ["a", "b"]
    assert arena.poses[0] == Pose(0.5, 0.5, math.pi / 2)
    assert arena.poses[1].heading == pytest.approx(-math.pi / 4)
    assert arena.obstacles.tolist() == [[1.5, 1.5, 0.1]]
    assert arena.bounds == (0.0, 0.0, 2.0, 2.0)


def test_ascii_arena_parses_cells_poses_and_obstacles(tmp_path: Path) -> None:
    arena = load_arena(write(tmp_path, "grid.txt", GOOD_ASCII))
    assert arena.name == "grid" and arena.cell == 0.5
    assert arena.pose_names == ["1", "2"]
    assert arena.poses[0] == Pose(0.75, 1.75, 0.0)
    assert arena.poses[1] == Pose(2.75, 0.75, math.pi / 2)
    assert arena.obstacles.shape == (1, 3) and arena.obstacles[0, :2].tolist() == [1.75, 0.75]
    # Walls are the boundaries between wall and free cells, merged: the inner box, the 2x1 block.
    assert arena.n_walls == 8
    assert not arena.is_free(1.5, 1.25, 0.01)  # inside the '##' block
    assert arena.is_free(1.25, 0.75, 0.1)


def test_random_free_pose_is_free_and_reproducible() -> None:
    arena = load_arena("maze")
    a = [arena.random_free_pose(np.random.default_rng(3), 0.05) for _ in range(2)]
    assert a[0] == a[1]
    rng = np.random.default_rng(4)
    poses = [arena.random_free_pose(rng, 0.05) for _ in range(300)]
    assert all(arena.clearance_at(p.x, p.y) > 0.05 for p in poses)
    assert all(-math.pi <= p.heading < math.pi for p in poses)
    xs = np.array([p.x for p in poses])
    assert xs.min() < 0.5 and xs.max() > 2.5  # spread over the whole maze


def test_unknown_arena_name_lists_the_shipped_ones() -> None:
    with pytest.raises(ArenaError, match="unknown arena 'nope'.*maze"):
        load_arena("nope")
    assert issubclass(ArenaError, EmbevoError)


TOML_CASES = [
    ("unknown key", GOOD_TOML.replace("walls =", "wals ="), r"key 'wals' \(line 3\): unknown key"),
    (
        "wall outside the bounds",
        GOOD_TOML.replace("[1.0, 1.2]]]", "[1.0, 2.5]]]"),
        r"key 'walls\[0\]\[1\]' \(line 3\): wall point \(1, 2.5\) is outside the bounds",
    ),
    (
        "pose overlapping a wall",
        GOOD_TOML.replace("a = [0.5, 0.5, 90]", "a = [0.98, 0.5, 90]"),
        r"key 'poses.a' \(line 6\): pose at \(0.98, 0.5\) overlaps a wall: it is 0.02 m",
    ),
    (
        "pose inside an obstacle",
        GOOD_TOML.replace("b = [1.5, 0.5, -45.0]", "b = [1.5, 1.5, 0]"),
        r"key 'poses.b' \(line 7\): pose at \(1.5, 1.5\) is inside the obstacle",
    ),
    (
        "pose inside a closed wall",
        GOOD_TOML.replace(
            "walls = [[[1.0, 0.0], [1.0, 1.2]]]",
            "walls = [[[1.2, 0.2], [1.8, 0.2], [1.8, 0.8], [1.2, 0.8], [1.2, 0.2]]]",
        ),
        r"key 'poses.b' \(line 7\): pose at \(1.5, 0.5\) is inside a wall",
    ),
    (
        "pose outside the boundary",
        GOOD_TOML.replace("a = [0.5, 0.5, 90]", "a = [2.5, 0.5, 90]"),
        r"key 'poses.a' \(line 6\): .* outside the outer boundary",
    ),
    (
        "open outer boundary",
        GOOD_TOML.replace("[0, 2], [0, 0]]", "[0, 2], [0, 0.5]]"),
        r"key 'boundary' \(line 2\): open outer boundary",
    ),
    (
        "wrong type of a pose",
        GOOD_TOML.replace("a = [0.5, 0.5, 90]", 'a = [0.5, "0.5", 90]'),
        r"key 'poses.a' \(line 6\): expected \[x, y, heading_deg\] of three numbers",
    ),
    (
        "wrong type of a wall point",
        GOOD_TOML.replace("[1.0, 1.2]]]", "[1.0]]]"),
        r"key 'walls\[0\]\[1\]' \(line 3\): expected a point \[x, y\]",
    ),
    (
        "wrong type of the name",
        GOOD_TOML.replace('name = "box"', "name = 3"),
        r"key 'name' \(line 1\): expected a non-empty string",
    ),
    (
        "wrong type of an obstacle",
        GOOD_TOML.replace("[[1.5, 1.5, 0.1]]", "[[1.5, 1.5]]"),
        r"key 'obstacles\[0\]' \(line 4\): expected \[x, y, r\]",
    ),
    ("a boolean is not a number", GOOD_TOML.replace("90]", "true]"), r"key 'poses.a'"),
    ("invalid TOML", GOOD_TOML.replace("walls =", "walls"), r"line 3, column \d+: invalid TOML"),
    ("missing poses", GOOD_TOML.split("[poses]")[0], r"missing table \[poses\]"),
]


@pytest.mark.parametrize(("case", "text", "message"), TOML_CASES, ids=[c[0] for c in TOML_CASES])
def test_toml_errors_name_file_key_line_and_expectation(
    tmp_path: Path, case: str, text: str, message: str
) -> None:
    path = write(tmp_path, "bad.toml", text)
    with pytest.raises(ArenaError, match=message) as info:
        load_arena(path)
    assert str(info.value).startswith(f"{path}: "), case
    assert "\n" not in str(info.value)


ASCII_CASES = [
    (
        "unknown character",
        GOOD_ASCII.replace("#..o.2#", "#..x.2#"),
        r"line 7, column 4: unknown character 'x' \(expected '#' wall, '.' free",
    ),
    (
        "open outer boundary",
        GOOD_ASCII.replace("#1....#", "#1.....").replace("#.##..#", "#.##..."),
        r"line 5, column 7: open outer boundary",
    ),
    (
        "ragged row",
        GOOD_ASCII.replace("#.##..#", "#.##.#"),
        r"line 6: row has 6 cells, expected 7 like the first row \(line 4\)",
    ),
    ("missing cell size", GOOD_ASCII.replace("cell = 0.5\n", ""), r"missing key 'cell'"),
    (
        "wrong type of the cell size",
        GOOD_ASCII.replace("cell = 0.5", "cell = big"),
        r"line 2: key 'cell': expected a positive number in metres, got 'big'",
    ),
    (
        "wrong type of a heading",
        GOOD_ASCII.replace("heading 2 = 90", "heading 2 = north"),
        r"line 3: key 'heading 2': expected a heading in degrees",
    ),
    ("unknown key", GOOD_ASCII.replace("heading 2", "heding 2"), r"line 3: unknown key 'heding 2'"),
    (
        "heading of a missing pose",
        GOOD_ASCII.replace("heading 2", "heading 7"),
        r"line 3: key 'heading 7': there is no pose '7'",
    ),
    (
        "duplicate pose",
        GOOD_ASCII.replace("#..o.2#", "#..o.1#"),
        r"line 7, column 6: pose '1' appears twice \(first at line 5\)",
    ),
    (
        "pose overlapping a wall",
        GOOD_ASCII.replace("cell = 0.5", "cell = 0.08"),
        r"line 5, column 2: pose 1: pose at .* overlaps a wall: it is 0.04 m",
    ),
    ("no pose", GOOD_ASCII.replace("1", ".").replace("2#", ".#"), r"no start pose"),
]


@pytest.mark.parametrize(("case", "text", "message"), ASCII_CASES, ids=[c[0] for c in ASCII_CASES])
def test_ascii_errors_name_file_line_and_expectation(
    tmp_path: Path, case: str, text: str, message: str
) -> None:
    path = write(tmp_path, "bad.txt", text)
    with pytest.raises(ArenaError, match=message) as info:
        load_arena(path)
    assert str(info.value).startswith(f"{path}: "), case


def test_missing_or_unreadable_files_are_arena_errors(tmp_path: Path) -> None:
    with pytest.raises(ArenaError, match="no such arena file"):
        load_arena(tmp_path / "missing.toml")
    binary = tmp_path / "bin.txt"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ArenaError, match="not UTF-8"):
        load_arena(binary)


def test_an_arena_is_parsed_once_and_each_load_is_its_callers_own() -> None:
    from embevo.sim import arena as arenas

    arenas._parsed.cache_clear()
    first = arenas.load_arena("maze")
    first.walls[0, 0] += 1.0  # a caller's change stays its own
    first.poses.clear()
    second = arenas.load_arena("maze")
    assert arenas._parsed.cache_info().hits == 1
    assert second is not first and second.poses and second.walls[0, 0] != first.walls[0, 0]
    fresh = arenas.parse_toml_arena(
        (arenas.resources.files("embevo.sim") / "arenas" / "maze.toml").read_text(), "maze.toml"
    )
    assert np.array_equal(second.walls, fresh.walls) and second.poses == fresh.poses


def test_free_mask_tests_each_distinct_point_once_with_the_same_answers() -> None:
    arena = load_arena("maze")
    rng = np.random.default_rng(3)
    xmin, ymin, xmax, ymax = arena.bounds
    spread = np.column_stack([rng.uniform(xmin, xmax, 40), rng.uniform(ymin, ymax, 40)])
    poses = np.array([[p.x, p.y] for p in arena.poses])
    odd = np.array([[np.nan, poses[0, 1]], [poses[0, 0], np.nan], [0.0, -0.0], [-0.0, 0.0]])
    points = np.concatenate([np.tile(poses, (5, 1)), spread, spread[:7], odd])
    points = points[rng.permutation(len(points))]
    one_by_one = np.array([arena._free_mask(p[None, :], 0.035)[0] for p in points])
    assert np.array_equal(arena.free_mask(points, 0.035), one_by_one)
    assert one_by_one.any() and not one_by_one.all()
