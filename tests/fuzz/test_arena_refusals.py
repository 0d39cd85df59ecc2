"""The issue's arena reproducers, and the resource estimates that refuse before writing."""

from pathlib import Path

import numpy as np
import pytest

from embevo.errors import EmbevoError
from embevo.experiment import preflight
from embevo.experiment.config import validate
from embevo.experiment.preflight import check_resources, grid_bytes
from embevo.experiment.runner import new_experiment
from embevo.sim import get_robot, load_arena
from embevo.sim.arena import _grid_segments, parse_ascii_arena, parse_toml_arena

BOX = "boundary = [[0, 0], [2, 0], [2, 2], [0, 2], [0, 0]]\n"


@pytest.mark.parametrize(
    "text,match",
    [
        (
            "boundary = [[0, 0], [2, 0], [2, 0], [2, 2], [0, 2], [0, 0]]\n[poses]\na = [1, 1, 0]\n",
            r"key 'boundary' \(line 1\): points 1 and 2 .* zero-length wall",
        ),
        (BOX + "walls = [[[1, 1], [1, 1]]]\n[poses]\na = [0.5, 0.5, 0]\n", r"'walls\[0\]'.*zero"),
        (BOX + "walls = [[[1, 1], [1, 1.0000000001]]]\n[poses]\na = [0.5, 0.5, 0]\n", r"zero"),
        (BOX + "[poses]\na = [1, 1, 1e308]\n", r"'poses.a'.*heading in degrees within \+-360"),
        (BOX + "[poses]\na = [1, 1, nan]\n", r"'poses.a'.*three numbers"),
        ("boundary = [[0, 0], [1e308, 0], [1e308, 1e308], [0, 0]]\n", r"within \+-100000 m"),
        (BOX + "obstacles = [[1, 1, 1e-300]]\n[poses]\na = [0.5, 0.5, 0]\n", r"positive radius"),
        ("boundary = " + "[" * 3000 + "]" * 3000 + "\n", r"invalid TOML: nested too deeply"),
        ("x = 1" + "0" * 5000 + "\n", r"invalid TOML"),
        (BOX + 'walls = "no"\n', r"key 'walls'.*expected a list of polylines"),
    ],
)
def test_bad_toml_arenas(text, match):
    with pytest.raises(EmbevoError, match=match):
        parse_toml_arena(text, display="a.toml")


@pytest.mark.parametrize(
    "text,match",
    [
        ("cell = 0.5\nheading 1 = nan\n#####\n#.1.#\n#####\n", r"line 2: key 'heading 1'"),
        ("cell = 0.5\nheading 1 = 1e308\n#####\n#.1.#\n#####\n", r"within \+-360"),
        ("cell = 1e-300\n#####\n#.1.#\n#####\n", r"key 'cell'.*from 0.001 to 100000"),
        ("cell = 1e300\n#####\n#.1.#\n#####\n", r"key 'cell'"),
        ("cell = 0.1\n" + ("#" * 1001 + "\n") * 3, r"1,001 columns, more than the limit 1000"),
        ("cell = 0.1\n" + ("###\n") * 1001, r"line 1002: the grid has 1,001 rows"),
        ("cell = 500\n" + "#" * 300 + "\n", r"m across, more than the limit"),
    ],
)
def test_bad_ascii_arenas(text, match):
    with pytest.raises(EmbevoError, match=match):
        parse_ascii_arena(text, display="a.txt")


def test_arena_names_that_are_no_file_names():
    with pytest.raises(EmbevoError, match=r"unknown arena .*\(300 characters\).*too long"):
        load_arena("x" * 300)


def test_a_folder_as_arena(tmp_path):
    folder = tmp_path / "a.toml"
    folder.mkdir()
    with pytest.raises(EmbevoError, match="is a folder"):
        load_arena(folder)


def test_a_huge_arena_file_is_refused_unread(tmp_path):
    path = tmp_path / "huge.txt"
    with path.open("w") as f:
        f.write("cell = 0.1\n")
        f.seek(20_000_000)
        f.write("#\n")
    with pytest.raises(EmbevoError, match=r"more than the limit of 16,000,000"):
        load_arena(path)


def old_grid_segments(mask: np.ndarray, cell: float) -> np.ndarray:
    """The cell-by-cell edge walk the vectorised version replaced: the reference."""
    n_rows, n_cols = mask.shape
    ymax = n_rows * cell
    segments = []

    def wall(r, c):
        return 0 <= r < n_rows and 0 <= c < n_cols and bool(mask[r, c])

    def inside(r, c):
        return 0 <= r < n_rows and 0 <= c < n_cols

    for r in range(-1, n_rows):
        for facing in (0, 1):
            start = None
            for c in range(n_cols + 1):
                edge = False
                if c < n_cols and inside(r, c) and inside(r + 1, c):
                    upper, lower = wall(r, c), wall(r + 1, c)
                    edge = (upper and not lower) if facing == 0 else (lower and not upper)
                if edge and start is None:
                    start = c
                elif not edge and start is not None:
                    y = ymax - (r + 1) * cell
                    segments.append((start * cell, y, c * cell, y))
                    start = None
    for c in range(-1, n_cols):
        for facing in (0, 1):
            start = None
            for r in range(n_rows + 1):
                edge = False
                if r < n_rows and inside(r, c) and inside(r, c + 1):
                    left, right = wall(r, c), wall(r, c + 1)
                    edge = (left and not right) if facing == 0 else (right and not left)
                if edge and start is None:
                    start = r
                elif not edge and start is not None:
                    x = (c + 1) * cell
                    segments.append((x, ymax - start * cell, x, ymax - r * cell))
                    start = None
    return np.array(segments, dtype=np.float64).reshape(-1, 4)


def test_grid_walls_are_the_same_segments_in_the_same_order():
    rng = np.random.default_rng(7)
    for _ in range(200):
        rows, cols = rng.integers(1, 25, 2)
        mask = rng.random((rows, cols)) < rng.random()
        cell = float(rng.choice([0.1, 0.25, 1.0]))
        assert np.array_equal(_grid_segments(mask, cell), old_grid_segments(mask, cell))


def random_grid(n: int, walls: float, seed: int = 0) -> str:
    rng = np.random.default_rng(seed)
    grid = np.where(rng.random((n, n)) < walls, "#", ".")
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = "#"
    middle = n // 2
    grid[middle - 2 : middle + 3, middle - 2 : middle + 3] = "."
    grid[middle, middle] = "1"
    return "cell = 0.1\n" + "\n".join("".join(row) for row in grid) + "\n"


CONFIG = {"runs": 2, "slots": 3, "algorithms": {"a": {"type": "online"}}}


def test_an_arena_whose_grid_outgrows_the_memory_is_refused_before_any_folder(
    tmp_path, monkeypatch
):
    """A 300-square grid of random walls needs about 250 MB to build its walls' grid: on a
    machine of 100 MB it is refused, saying so, and nothing is written."""
    path = tmp_path / "big.txt"
    path.write_text(random_grid(300, 0.2))
    config = validate({**CONFIG, "arena": str(path)})
    monkeypatch.setattr(preflight, "physical_memory", lambda: 100_000_000)
    with pytest.raises(EmbevoError, match=r"would need about [\d.]+ MB of memory for the wall"):
        new_experiment(tmp_path / "out", config)
    assert not (tmp_path / "out").exists()


def test_grid_memory_grows_with_the_walls():
    robot = get_robot("paper-sim")
    small = parse_ascii_arena(random_grid(100, 0.2, 1))
    large = parse_ascii_arena(random_grid(200, 0.2, 1))
    assert large.n_walls > 3 * small.n_walls
    assert grid_bytes(large, robot) > 2 * grid_bytes(small, robot)
    assert grid_bytes(load_arena("maze"), robot) < 5e6


@pytest.mark.parametrize(
    "change,match",
    [
        ({"slots": 10**9, "runs": 100}, r"need at least [\d,.]+ [GT]B of disk .* free at"),
        (
            {
                "runs": 100_000,
                "algorithms": {"a": {"type": "online", "hall_of_fame_size": 100_000}},
            },
            r"the runs would hold about [\d,.]+ TB of memory",
        ),
        (
            {"runs": 1000, "slots": 10**9, "checkpoint_every": 10**9},
            r"'checkpoint_every'.*would hold about [\d,.]+ TB of memory",
        ),
    ],
)
def test_runs_that_cannot_fit_are_refused_before_any_folder(tmp_path, change, match):
    config = validate({**CONFIG, **change})
    with pytest.raises(EmbevoError, match=match):
        check_resources(config, tmp_path / "out")
    with pytest.raises(EmbevoError, match=match):
        new_experiment(tmp_path / "out", config)
    assert not (tmp_path / "out").exists()


def test_a_paper_sized_experiment_fits(tmp_path):
    check_resources(validate({**CONFIG, "runs": 14, "slots": 600}), Path(tmp_path) / "x" / "y")
