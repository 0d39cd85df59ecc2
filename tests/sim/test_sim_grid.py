"""The walls' grid: cells sharing a table of distinct lists, and the preflight's view of it."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from embevo.experiment.preflight import grid_bytes
from embevo.sim import BatchWorld, get_robot, load_arena
from embevo.sim import world as world_module
from embevo.sim.arena import Arena
from embevo.sim.bench import swarm_arena

PAPER = get_robot("paper-sim")


def _pairs_per_cell(monkeypatch: pytest.MonkeyPatch, arena: object, robot: object) -> tuple:
    """A world, and the (cell, item) pairs of walls and discs its grid was built from."""
    seen = []
    near = world_module._cells_near

    def spy(*args: object) -> tuple[np.ndarray, np.ndarray]:
        seen.append(near(*args))
        return seen[-1]

    monkeypatch.setattr(world_module, "_cells_near", spy)
    monkeypatch.setattr(world_module, "_GRIDS", {})  # built anew, not the process's
    return BatchWorld(arena, robot, 1), seen


@pytest.mark.parametrize(
    ("arena", "robot"),
    [("maze", "paper-sim"), ("labyrinth", "epuck"), ("field", "thymio"), (None, "paper-sim")],
)
def test_every_cell_lists_its_walls_and_discs_in_order(
    monkeypatch: pytest.MonkeyPatch, arena: str | None, robot: str
) -> None:
    the_arena = load_arena(arena) if arena else swarm_arena(300)
    world, ((seg_cell, seg_item), (circ_cell, circ_item)) = _pairs_per_cell(
        monkeypatch, the_arena, get_robot(robot)
    )
    geo = world._geo
    cells = geo.nx * geo.ny
    assert geo.cell_list.shape == (cells,) and geo.lists.shape[1] == 4
    spans = geo.lists[geo.cell_list]
    for c in np.unique(np.concatenate([seg_cell, circ_cell, [0, cells - 1]])):
        s0, s1, c0, c1 = spans[c]
        assert geo.seg_idx[s0:s1].tolist() == seg_item[seg_cell == c].tolist()
        assert geo.circ_idx[c0:c1].tolist() == circ_item[circ_cell == c].tolist()
    empty = np.setdiff1d(np.arange(cells), np.concatenate([seg_cell, circ_cell]))
    assert np.all(spans[empty, 1] == spans[empty, 0]) and np.all(spans[empty, 3] == spans[empty, 2])
    assert len(geo.lists) < cells  # cells share lists: the table is smaller than the grid


def _diagonal_walls(n: int, size: float = 60.0) -> Arena:
    """Long walls at random angles: blocks of cells to test much larger than the cells kept."""
    rng = np.random.default_rng(3)
    corners = np.array([[0, 0], [size, 0], [size, size], [0, size]], dtype=float)
    box = np.column_stack([corners, np.roll(corners, -1, axis=0)])
    return Arena(
        name="diagonal",
        walls=np.vstack([box, rng.random((n, 4)) * size]),
        obstacles=rng.random((40, 3)) * [size, size, 1.0],
        poses=[(size / 2, size / 2, 0.0)],
        pose_names=["middle"],
        boundary=corners,
    )


@pytest.mark.parametrize("which", ["maze", "swarm", "diagonal"])
def test_preflight_bounds_the_grids_measured_peak(
    monkeypatch: pytest.MonkeyPatch, which: str
) -> None:
    """The estimate is at least the build's peak memory (tracemalloc), and not far above it;
    the pairs it counts bound the pairs the build keeps."""
    arena = {
        "maze": lambda: load_arena("maze"),
        "swarm": lambda: swarm_arena(2000),  # enough cells for the cap to set their width
        "diagonal": lambda: _diagonal_walls(150),
    }[which]()
    cells, _, kept_bound = world_module.grid_pairs(arena, PAPER)
    BatchWorld(arena, PAPER, 1)  # what a first build allocates once (numpy's caches)
    tracemalloc.start()
    try:
        world, seen = _pairs_per_cell(monkeypatch, arena, PAPER)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    rows, cols = world.grid_shape
    assert cells == rows * cols <= world_module._GRID_CELLS_CAP * 1.01
    assert sum(len(cell) for cell, _ in seen) <= kept_bound
    assert peak <= grid_bytes(arena, PAPER) <= 2.0 * peak
