"""Sensors against hand-computed geometry, motion, collisions, sliding and no tunnelling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from embevo.sim import BatchWorld, RobotSpec, get_robot, load_arena
from embevo.sim.arena import parse_toml_arena
from embevo.sim.geometry import sensor_readings

BOX = parse_toml_arena(
    """
boundary = [[0, 0], [2, 0], [2, 2], [0, 2], [0, 0]]
[poses]
1 = [1, 1, 0]
""",
    display="box.toml",
)
PILLAR = parse_toml_arena(
    """
boundary = [[0, 0], [2, 0], [2, 2], [0, 2], [0, 0]]
obstacles = [[1.3, 1.0, 0.1]]
[poses]
1 = [1, 1, 0]
""",
    display="pillar.toml",
)
# A wall across the whole box at x = 1: nothing can get from one side to the other.
SPLIT = parse_toml_arena(
    """
boundary = [[0, 0], [2, 0], [2, 2], [0, 2], [0, 0]]
walls = [[[1.0, 0.0], [1.0, 2.0]]]
[poses]
1 = [0.5, 1, 0]
""",
    display="split.toml",
)
PAPER = get_robot("paper-sim")
# One sensor to each side, each with its own range, to check readings one by one.
PROBE = RobotSpec(
    name="probe",
    radius=0.05,
    sensor_angles=(0.0, math.pi / 2, math.pi, -math.pi / 2),
    sensor_ranges=(0.2, 0.3, 0.4, 0.5),
    v_max=0.2,
    w_max=1.0,
    dt=0.1,
)


def one(arena, robot, pose, **kwargs) -> BatchWorld:
    world = BatchWorld(arena, robot, 1, **kwargs)
    world.reset(np.array([pose], dtype=float))
    return world


@pytest.mark.parametrize("gap", [0.0, 0.03, 0.1, 0.15, 0.19, 0.25])
def test_sensors_facing_a_wall_read_the_hand_computed_distance(gap: float) -> None:
    # Paper-sim robot facing the east wall (x = 2) with its rim `gap` metres from it: a ray at
    # angle a (cos a > 0) reaches the wall (gap + r) / cos(a) from the centre; the north and
    # south walls are 1 m away, out of reach; rays pointing backwards see nothing.
    x = 2.0 - PAPER.radius - gap
    readings = one(BOX, PAPER, (x, 1.0, 0.0)).readings[0]
    for k, angle in enumerate(PAPER.sensor_angles):
        if math.cos(angle) > 0:
            along = (gap + PAPER.radius) / math.cos(angle)
            expected = min(1.0, (along - PAPER.radius) / 0.2)
        else:
            expected = 1.0
        assert readings[k] == pytest.approx(expected, abs=1e-12), k
    front = ((gap + PAPER.radius) / math.cos(math.radians(20)) - PAPER.radius) / 0.2
    assert readings[0] == readings[1] == pytest.approx(min(1.0, front), abs=1e-12)


def test_each_sensor_reads_its_own_gap_over_its_own_range() -> None:
    # Probe at (1.9, 1.75), heading east: east wall 0.05 m from the rim (range 0.2 -> 0.25),
    # north wall 0.2 m (range 0.3 -> 2/3), west and south walls out of range.
    readings = one(BOX, PROBE, (1.9, 1.75, 0.0)).readings[0]
    assert readings == pytest.approx([0.25, 0.2 / 0.3, 1.0, 1.0], abs=1e-12)
    # Turned to face north: the same walls now fall on other sensors.
    readings = one(BOX, PROBE, (1.9, 1.75, math.pi / 2)).readings[0]
    assert readings == pytest.approx([0.2 / 0.3 * 0.3 / 0.2, 1.0, 1.0, 0.05 / 0.5], abs=1e-12)


def test_a_round_obstacle_is_seen_at_its_near_side() -> None:
    # Pillar of radius 0.1 centred 0.3 m ahead: its near side is 0.2 m from the centre.
    readings = one(PILLAR, PROBE, (1.0, 1.0, 0.0)).readings[0]
    assert readings[0] == pytest.approx((0.2 - 0.05) / 0.2, abs=1e-12)
    assert readings[1:].tolist() == [1.0, 1.0, 1.0]


@pytest.mark.parametrize("name", ["maze", "labyrinth", "loop"])
def test_compiled_sensors_match_the_plain_numpy_reference(name: str) -> None:
    # Checks the broad phase: every ray against every wall in numpy vs the grid in numba.
    arena = load_arena(name)
    rng = np.random.default_rng(11)
    poses = np.array([arena.random_free_pose(rng, PAPER.radius) for _ in range(300)])
    world = BatchWorld(arena, PAPER, len(poses))
    got = world.reset(poses)
    assert got == pytest.approx(sensor_readings(arena, PAPER, poses), abs=1e-9)
    assert (got < 1).any(axis=1).mean() > 0.3  # many poses do see a wall


def test_straight_drive_and_turn_on_the_spot() -> None:
    world = one(BOX, PAPER, (1.0, 1.0, 0.0))
    readings, speeds, reward = world.step(np.array([[1.0, 0.0]]))
    assert world.poses[0] == pytest.approx([1.0 + PAPER.v_max * PAPER.dt, 1.0, 0.0], abs=1e-12)
    assert speeds[0] == pytest.approx([1.0, 0.0], abs=1e-12)
    assert reward[0] == pytest.approx(1.0 * 1.0 * readings[0].min(), abs=1e-12)
    _, speeds, reward = world.step(np.array([[0.0, -1.0]]))
    assert world.poses[0][2] == pytest.approx(-PAPER.w_max * PAPER.dt, abs=1e-12)
    assert speeds[0].tolist() == [0.0, 1.0] and reward[0] == 0.0
    _, speeds, _ = world.step(np.array([[-0.5, 0.25]]))  # backwards counts by its magnitude
    assert speeds[0] == pytest.approx([0.5, 0.25], abs=1e-12)


def test_pushing_a_wall_stops_at_contact_with_zero_measured_speed() -> None:
    world = one(BOX, PAPER, (1.8, 1.0, 0.0))
    for _ in range(20):
        readings, speeds, reward = world.step(np.array([[1.0, 0.0]]))
    x = world.poses[0][0]
    assert 2.0 - PAPER.radius - 1e-6 < x <= 2.0 - PAPER.radius
    assert speeds[0][0] < 1e-5 and reward[0] < 1e-5  # pushing a wall: v = 0
    assert readings[0][:2] == pytest.approx(
        (PAPER.radius / math.cos(math.radians(20)) - PAPER.radius) / 0.2, abs=1e-5
    )


def test_driving_into_a_wall_at_an_angle_slides_along_it() -> None:
    # 45 degrees into the east wall: the robot ends up sliding north along it.
    world = one(BOX, PAPER, (1.9, 1.0, math.pi / 4))
    y0 = world.poses[0][1]
    for _ in range(5):
        _, speeds, _ = world.step(np.array([[1.0, 0.0]]))
    x, y, _ = world.poses[0]
    assert x <= 2.0 - PAPER.radius and x > 2.0 - PAPER.radius - 1e-6
    assert y > y0 + 0.04
    # Once in contact, only the tangential part of the command moves it: cos(45 deg).
    assert speeds[0][0] == pytest.approx(math.cos(math.pi / 4), abs=1e-6)


def test_wheel_drive_kinematics_and_normalisation() -> None:
    epuck = get_robot("epuck")
    assert epuck.w_max == pytest.approx(2 * epuck.v_max / epuck.axle)
    world = one(BOX, epuck, (1.0, 1.0, 0.0))
    _, speeds, _ = world.step(np.array([[1.0, 1.0]]))  # both wheels forward: straight
    assert world.poses[0] == pytest.approx([1.0 + epuck.v_max * epuck.dt, 1.0, 0.0], abs=1e-12)
    assert speeds[0] == pytest.approx([1.0, 0.0], abs=1e-12)
    _, speeds, _ = world.step(np.array([[-1.0, 1.0]]))  # spin counter-clockwise
    assert speeds[0] == pytest.approx([0.0, 1.0], abs=1e-12)
    assert world.poses[0][2] == pytest.approx(epuck.w_max * epuck.dt, abs=1e-12)
    _, speeds, _ = world.step(np.array([[0.5, 1.0]]))  # v = 0.75 v_max, w = 0.25 w_max
    assert speeds[0] == pytest.approx([0.75, 0.25], abs=1e-9)


def test_presets_have_the_specified_sensors() -> None:
    assert PAPER.n_sensors == 8 and PAPER.n_genes == 18 and PAPER.drive == "vw"
    bioloid = get_robot("bioloid")
    assert bioloid.n_sensors == 7 and bioloid.n_genes == 16 and bioloid.drive == "wheels"
    epuck = get_robot("epuck")
    assert sorted(round(math.degrees(a)) for a in epuck.sensor_angles) == sorted(
        [17, -17, 50, -50, 90, -90, 148, -148]
    )
    assert set(epuck.sensor_ranges) == {0.07}
    thymio = get_robot("thymio")
    front = [a for a in thymio.sensor_angles if abs(a) < math.pi / 2]
    assert thymio.n_sensors == 7 and len(front) == 5


def test_robots_in_a_shared_arena_collide_and_see_each_other() -> None:
    world = BatchWorld(BOX, PAPER, 2, shared=True)
    readings = world.reset(np.array([[0.7, 1.0, 0.0], [1.3, 1.0, math.pi]]))
    assert np.all(readings == 1.0)  # 0.5 m apart: out of range
    for _ in range(30):
        readings, speeds, _ = world.step(np.array([[1.0, 0.0], [1.0, 0.0]]))
        a, b = world.poses[:, :2]
        assert np.hypot(*(a - b)) >= 2 * PAPER.radius - 1e-9
    assert np.hypot(*(a - b)) < 2 * PAPER.radius + 1e-5  # touching
    assert np.all(speeds[:, 0] < 1e-5)
    assert np.all(readings[:, :2] < 0.1)  # each sees the other right in front
    expected = sensor_readings(BOX, PAPER, world.poses, shared=True)
    assert readings == pytest.approx(expected, abs=1e-9)


def test_robots_in_separate_copies_pass_through_each_other() -> None:
    world = BatchWorld(BOX, PAPER, 2, shared=False)
    world.reset(np.array([[0.7, 1.0, 0.0], [1.3, 1.0, math.pi]]))
    for _ in range(30):
        readings, _, _ = world.step(np.array([[1.0, 0.0], [1.0, 0.0]]))
    assert world.poses[0][0] > 1.3 and world.poses[1][0] < 0.7
    assert np.all(readings == 1.0)


def test_reset_rejects_poses_in_walls_and_overlapping_robots() -> None:
    from embevo.errors import EmbevoError

    with pytest.raises(EmbevoError, match=r"poses\[0\].*not free space"):
        one(BOX, PAPER, (0.02, 1.0, 0.0))
    with pytest.raises(EmbevoError, match="expected shape"):
        BatchWorld(BOX, PAPER, 2).reset([(1.0, 1.0, 0.0)])
    with pytest.raises(EmbevoError, match="overlap"):
        BatchWorld(BOX, PAPER, 2, shared=True).reset([(1.0, 1.0, 0.0), (1.05, 1.0, 0.0)])


# ---------------------------------------------------------------------------------------------
# No tunnelling, property-based


def _spec(v_max: float, w_max: float, drive: str) -> RobotSpec:
    return RobotSpec(
        name="fast",
        radius=PAPER.radius,
        sensor_angles=PAPER.sensor_angles,
        sensor_ranges=PAPER.sensor_ranges,
        v_max=v_max,
        w_max=w_max,
        dt=0.1,
        drive=drive,
        axle=0.08,
    )


outputs_strategy = st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=12)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    y=st.floats(0.1, 1.9),
    heading=st.floats(-math.pi, math.pi),
    v_max=st.floats(0.01, 200.0),
    drive=st.sampled_from(["vw", "wheels"]),
    outputs=outputs_strategy,
)
def test_no_tunnelling_through_a_wall_at_any_speed(y, heading, v_max, drive, outputs) -> None:
    world = one(SPLIT, _spec(v_max, 3.0, drive), (0.9, y, heading))
    for out in outputs:
        world.step(np.array([out]))
        x, y_now, _ = world.poses[0]
        assert x <= 1.0 - PAPER.radius + 1e-9  # never on or past the wall at x = 1
        assert SPLIT.clearance_at(x, y_now) >= PAPER.radius - 1e-9


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    name=st.sampled_from(["maze", "labyrinth"]),
    seed=st.integers(0, 2**32 - 1),
    v_max=st.floats(0.01, 100.0),
    outputs=outputs_strategy,
)
def test_robots_stay_in_free_space_of_the_mazes(name, seed, v_max, outputs) -> None:
    arena = load_arena(name)
    rng = np.random.default_rng(seed)
    world = BatchWorld(arena, _spec(v_max, 6.0, "vw"), 3)
    world.reset([arena.random_free_pose(rng, PAPER.radius) for _ in range(3)])
    for out in outputs:
        world.step(np.array([out] * 3))
        for x, y, _ in world.poses:
            assert arena.is_free(x, y, PAPER.radius - 1e-9)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), v_max=st.floats(0.05, 20.0), n=st.integers(2, 12))
def test_shared_robots_never_overlap(seed: int, v_max: float, n: int) -> None:
    rng = np.random.default_rng(seed)
    arena = load_arena("open")
    poses: list = []
    while len(poses) < n:
        p = arena.random_free_pose(rng, PAPER.radius)
        if all(math.hypot(p.x - q.x, p.y - q.y) >= 2 * PAPER.radius for q in poses):
            poses.append(p)
    world = BatchWorld(arena, _spec(v_max, 3.0, "vw"), n, shared=True)
    world.reset(poses)
    for _ in range(15):
        world.step(rng.uniform(-1, 1, (n, 2)))
        xy = world.poses[:, :2]
        dist = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
        assert dist[~np.eye(n, dtype=bool)].min() >= 2 * PAPER.radius - 1e-9
        assert all(arena.is_free(x, y, PAPER.radius - 1e-9) for x, y in xy)


def test_crowded_shared_arena_sensing_matches_the_reference() -> None:
    # Many robots close together: the robots' spatial hash must find every neighbour in range.
    rng = np.random.default_rng(21)
    arena = load_arena("open")
    poses: list = []
    while len(poses) < 80:
        p = arena.random_free_pose(rng, PAPER.radius)
        if all(math.hypot(p.x - q.x, p.y - q.y) >= 2 * PAPER.radius for q in poses):
            poses.append(p)
    world = BatchWorld(arena, PAPER, len(poses), shared=True)
    world.reset(poses)
    n = len(poses)
    for _ in range(10):
        readings, _, _ = world.step(rng.uniform(-1, 1, (n, 2)))
        xy = world.poses[:, :2]
        dist = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
        assert dist[~np.eye(n, dtype=bool)].min() >= 2 * PAPER.radius - 1e-9
    expected = sensor_readings(arena, PAPER, world.poses, shared=True)
    assert readings == pytest.approx(expected, abs=1e-9)
    alone = sensor_readings(arena, PAPER, world.poses, shared=False)
    assert np.sum(expected < alone - 1e-9) > 20  # robots do see each other here
