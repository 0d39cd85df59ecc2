"""Sensor rays as drawn (`embevo show --rays`, replays) end where the simulator's rays hit."""

import numpy as np
import pytest
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from embevo.sim import BatchWorld, get_robot, load_arena
from embevo.sim.render import RAY_COLOR, draw_arena, ray_segments


def simulated_lengths(arena, robot, poses, shared=False):
    """Each ray's length from the robot's centre, from the simulator's own readings."""
    world = BatchWorld(arena, robot, len(poses), shared=shared)
    readings = world.reset(poses)
    return robot.radius + readings * np.asarray(robot.sensor_ranges)


def segment_distance(point, walls):
    """The distance from `point` to the nearest wall segment (x0, y0, x1, y1)."""
    a, b = walls[:, :2], walls[:, 2:]
    t = np.clip(np.einsum("ij,ij->i", point - a, b - a) / np.einsum("ij,ij->i", b - a, b - a), 0, 1)
    return np.min(np.linalg.norm(a + t[:, None] * (b - a) - point, axis=1))


@pytest.mark.parametrize(
    ("arena_name", "robot_name"), [("maze", "paper-sim"), ("labyrinth", "thymio")]
)
def test_drawn_rays_end_at_the_simulators_hits(arena_name, robot_name):
    arena, robot = load_arena(arena_name), get_robot(robot_name)
    poses = np.array([[p.x, p.y, p.heading] for p in arena.poses])
    ax = Figure().add_subplot()
    draw_arena(arena, ax=ax, robots=poses, rays=True, robot=robot)
    (rays,) = [
        c for c in ax.collections
        if isinstance(c, LineCollection) and np.allclose(c.get_colors()[0][:3], _rgb(RAY_COLOR))
    ]  # fmt: skip
    drawn = np.array(rays.get_segments()).reshape(len(poses), robot.n_sensors, 2, 2)
    lengths = np.linalg.norm(drawn[:, :, 1] - poses[:, None, :2], axis=-1)
    np.testing.assert_allclose(lengths, simulated_lengths(arena, robot, poses), atol=1e-9)
    full = robot.radius + np.asarray(robot.sensor_ranges)
    cut = lengths < full - 1e-6
    assert cut.any()  # some rays hit a wall within range: they end on that wall
    for i, k in zip(*np.nonzero(cut), strict=True):
        assert segment_distance(drawn[i, k, 1], arena.walls) < 1e-9


def test_rays_stop_at_other_robots_in_a_shared_arena():
    arena, robot = load_arena("open"), get_robot("paper-sim")
    angle = robot.sensor_angles[1]  # the other robot 15 cm away along robot 0's second ray
    poses = np.array([[1.0, 1.0, 0.0], [1.0 + 0.15 * np.cos(angle), 1.0 + 0.15 * np.sin(angle), 0]])
    segments = ray_segments(arena, robot, poses, shared=True)
    lengths = np.linalg.norm(segments[:, :, 1] - poses[:, None, :2], axis=-1)
    np.testing.assert_allclose(
        lengths, simulated_lengths(arena, robot, poses, shared=True), atol=1e-9
    )
    assert lengths[0, 1] == pytest.approx(0.15 - robot.radius, abs=1e-9)


def _rgb(colour):
    from matplotlib.colors import to_rgb

    return to_rgb(colour)
