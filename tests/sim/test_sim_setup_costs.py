"""What a world shares with the others of its process (grid, compiled entries), run_slot's
quick argument checks, and numba's start-up without scipy.linalg: each keeps the results
and the errors of the full path."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from embevo.errors import EmbevoError
from embevo.sim import BatchWorld, get_robot, load_arena
from embevo.sim import world as world_module

MAZE = load_arena("maze")
PAPER = get_robot("paper-sim")


def _slot(world: BatchWorld, genomes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    world.reset(MAZE.poses[: world.n_robots])
    return world.run_slot(genomes, 5, 15, trajectory=True)


def test_worlds_of_one_arena_and_robot_share_a_grid_that_gives_the_same_results() -> None:
    genomes = np.random.default_rng(3).uniform(-4, 4, (3, PAPER.n_genes))
    first, second = BatchWorld(MAZE, PAPER, 3), BatchWorld(MAZE, PAPER, 3)
    assert second._geo.segs is first._geo.segs and second._geo.lists is first._geo.lists
    assert second.grid_shape == first.grid_shape and second.grid_cell == first.grid_cell
    shared = _slot(second, genomes)
    world_module._GRIDS.clear()
    fresh = BatchWorld(MAZE, PAPER, 3)
    assert fresh._geo.segs is not first._geo.segs  # built anew
    for a, b in zip(shared, _slot(fresh, genomes), strict=True):
        np.testing.assert_array_equal(a, b)
    bigger = get_robot("bioloid")  # another reach: another grid
    assert BatchWorld(MAZE, bigger, 1)._geo.lists is not first._geo.lists


def test_a_new_world_calls_the_entries_found_by_another_and_gets_its_own_results() -> None:
    genomes = np.random.default_rng(4).uniform(-4, 4, (2, PAPER.n_genes))
    first = BatchWorld(MAZE, PAPER, 2)
    expected = _slot(first, genomes)
    kernel = first._drivers.slot_independent
    second = BatchWorld(MAZE, PAPER, 2)
    got = _slot(second, genomes)
    assert second._entries[kernel] is first._entries[kernel]  # taken from the process's
    for a, b in zip(expected, got, strict=True):
        np.testing.assert_array_equal(a, b)


def test_run_slot_takes_what_the_full_checks_took_and_refuses_what_they_refused() -> None:
    world = BatchWorld(MAZE, PAPER, 2)
    world.reset(MAZE.poses[:2])
    genomes = np.random.default_rng(5).uniform(-4, 4, (2, PAPER.n_genes))
    expected = world.get_state()
    fit = world.run_slot(genomes, 3, 4)
    for form in (
        genomes.copy(),  # the same values, another array
        np.asfortranarray(genomes),  # not C-contiguous: copied
        genomes.tolist(),  # not an array
    ):
        world.set_state(expected)
        np.testing.assert_array_equal(world.run_slot(form, np.int64(3), 4), fit)
    readonly = genomes.copy()
    readonly.flags.writeable = False
    world.set_state(expected)
    np.testing.assert_array_equal(world.run_slot(readonly, 3, np.int32(4)), fit)
    for bad, label in ((-1, "recovery_steps"), (True, "recovery_steps"), (2.0, "recovery_steps")):
        with pytest.raises(EmbevoError, match=label):
            world.run_slot(genomes, bad, 1)
    with pytest.raises(EmbevoError, match="evaluation_steps"):
        world.run_slot(genomes, 1, -2)
    with pytest.raises(EmbevoError, match=r"genomes: expected shape \(2, 18\)"):
        world.run_slot(genomes[:, :16].copy(), 1, 1)
    with pytest.raises(EmbevoError, match="stop"):
        world.run_slot_part(genomes, 1, 3, 2, np.zeros(2))
    with pytest.raises(EmbevoError, match="start"):
        world.run_slot_part(genomes, 1, -1, 2, np.zeros(2))


def test_numba_starts_without_scipy_linalg_and_still_finds_the_blas() -> None:
    code = (
        "import sys, numpy as np\n"
        "from embevo.sim import BatchWorld, get_robot, load_arena\n"
        "w = BatchWorld(load_arena('maze'), get_robot('paper-sim'), 1)\n"
        "w.reset(w.arena.poses[:1]); w.run_slot(np.zeros((1, 18)), 1, 1)\n"
        "import numba.np.arraymath as am, numba.np.linalg as la\n"
        "print('scipy.linalg' in sys.modules, am._HAVE_BLAS, am.ensure_blas is la.ensure_blas)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    ).stdout.split()
    assert out == ["False", "True", "True"]
