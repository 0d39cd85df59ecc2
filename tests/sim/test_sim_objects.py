"""Energy items, lights, energy and coverage on constructed cases with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from embevo.sim import senses
from embevo.sim.arena import ArenaError, parse_ascii_arena, parse_toml_arena
from embevo.sim.items import light_on
from embevo.sim.robot import RobotSpec, get_robot
from embevo.sim.tasks import EnergyModel, Task, get_task
from embevo.sim.world import BatchWorld

BOX = """
boundary = [[0, 0], [2, 0], [2, 2], [0, 2], [0, 0]]
walls = WALLS
[poses]
a = [0.5, 1.0, 0]
b = [1.5, 0.5, 0]
"""
# One ray straight ahead (and a light sensor there): readings are easy to work out.
PROBE = RobotSpec(
    name="probe", radius=0.05, sensor_angles=(0.0,), sensor_ranges=(0.2,), v_max=0.2,
    w_max=1.0, dt=0.1, item_rays=True, light_angles=(0.0,), energy_sense=True,
    ground_sense=True,
)  # fmt: skip


def box(items: str = "", lights: str = "", walls: str = "[]") -> object:
    return parse_toml_arena(BOX.replace("WALLS", walls) + items + lights, "box.toml")


class Gather(Task):
    """A test task: the forage reward with a chosen energy model."""

    name = "gather"
    senses = ("items", "energy")

    def __init__(self, energy: EnergyModel | None = None) -> None:
        self.energy = energy

    @property
    def reward(self):
        return senses.forage_reward


def still(world: BatchWorld, steps: int) -> list[np.ndarray]:
    """Step with zero outputs; each step's state."""
    states = []
    for _ in range(steps):
        world.step(np.zeros((world.n_robots, 2)))
        states.append(world.get_state())
    return states


def test_an_item_is_sensed_at_its_distance_and_hidden_by_a_wall():
    # Item centre 0.68: its near side is 0.65, 0.1 m beyond the rim (0.55) of a 0.2 m ray.
    items = "[[items]]\npositions = [[0.68, 1.0]]\nradius = 0.03\n"
    world = BatchWorld(box(items), PROBE, 1, task=Gather())
    readings = world.reset([(0.5, 1.0, 0.0)])
    assert readings[0, 0] == 1.0  # the distance ray does not see items
    assert readings[0, 1] == pytest.approx(0.5, abs=1e-12)
    hidden = BatchWorld(box(items, walls="[[[0.6, 0.5], [0.6, 1.5]]]"), PROBE, 1, task=Gather())
    readings = hidden.reset([(0.5, 1.0, 0.0)])
    assert readings[0, 0] == pytest.approx(0.25, abs=1e-12)  # the wall, 0.05 beyond the rim
    assert readings[0, 1] == 1.0  # the item behind it is not seen


def test_a_wall_shadows_a_light():
    lights = "[[lights]]\nposition = [1.5, 1.0]\nrange = 2.0\n"
    world = BatchWorld(box(lights=lights), PROBE, 1, task=Gather())
    readings = world.reset([(0.5, 1.0, 0.0)])
    assert readings[0, 2] == pytest.approx(1.0 - 0.95 / 2.0)  # sensor on the rim, 0.95 m off
    assert world.get_state()["light"][0] == pytest.approx(0.5)  # the centre, 1 m off
    walled = box(lights=lights, walls="[[[1.0, 0.5], [1.0, 1.5]]]")
    shadowed = BatchWorld(walled, PROBE, 1, task=Gather())
    assert shadowed.reset([(0.5, 1.0, 0.0)])[0, 2] == 0.0
    assert shadowed.get_state()["light"][0] == 0.0


def test_a_light_follows_its_schedule():
    lights = "[[lights]]\nposition = [1.5, 1.0]\nperiod = 10\non = 4\nphase = 3\n"
    arena = box(lights=lights)
    world = BatchWorld(arena, PROBE, 1, task=Gather())
    world.reset([(0.5, 1.0, 0.0)])
    seen = [s["readings"][0, 2] > 0 for s in still(world, 25)]
    assert seen == [light_on(arena.lights[0], t) for t in range(1, 26)]
    assert seen.count(True) == 8  # steps 7-10 and 17-20: (t + 3) % 10 < 4


def test_an_eaten_item_regrows_after_its_delay_not_before():
    items = "[[items]]\npositions = [[0.5, 1.0]]\nenergy = 0.25\nregrow = 5\n"
    world = BatchWorld(box(items), PROBE, 1, task=Gather())
    world.reset([(0.5, 1.0, 0.0)])  # standing on the item
    gained = [s["gained"][0] for s in still(world, 12)]
    assert gained == [0.25, 0, 0, 0, 0, 0.25, 0, 0, 0, 0, 0.25, 0]
    never = BatchWorld(box(items.replace("regrow = 5", "regrow = 0")), PROBE, 1, task=Gather())
    never.reset([(0.5, 1.0, 0.0)])
    assert [s["gained"][0] for s in still(never, 8)] == [0.25] + [0.0] * 7
    assert not never.item_present(0)[0]
    never.restore_items()
    assert never.item_present(0)[0]


def test_energy_adds_up_and_a_robot_at_zero_stops():
    items = "[[items]]\npositions = [[0.8, 1.0], [1.1, 1.0], [1.4, 1.0]]\nenergy = 0.1\n"
    model = EnergyModel(initial=0.5, maximum=1.0, cost_step=0.001, cost_speed=0.002)
    world = BatchWorld(box(items), PROBE, 1, task=Gather(model))
    world.reset([(0.5, 1.0, 0.0)])
    gains = costs = 0.0
    for _ in range(50):  # straight east at full speed, over the three items
        _, speeds, rewards = world.step(np.array([[1.0, 0.0]]))
        gains += rewards[0]
        costs += 0.001 + 0.002 * speeds[0, 0]
    assert gains == pytest.approx(0.3)
    assert world.energy[0] == pytest.approx(0.5 + gains - costs, abs=1e-12)
    assert world.readings[0, 3] == pytest.approx(world.energy[0])  # energy sense: e / max
    starving = BatchWorld(box(), PROBE, 1, task=Gather(EnergyModel(initial=0.05, cost_step=0.01)))
    starving.reset([(0.5, 1.0, 0.0)])
    poses = []
    for _ in range(12):
        starving.step(np.array([[1.0, 0.0]]))
        poses.append(starving.poses[0, 0])
    assert starving.energy[0] == 0.0 and not starving.alive[0]
    stopped = int(np.argmax(np.diff(poses) == 0.0))
    assert 4 <= stopped <= 6 and len(set(poses[stopped:])) == 1  # it stopped, and stays
    starving.energy = np.array([0.5])  # energy given back (a swarm's exchange): it goes on
    starving.step(np.array([[1.0, 0.0]]))
    assert starving.poses[0, 0] > poses[-1] and starving.alive[0]


def test_items_eaten_in_a_shared_arena_are_gone_for_every_robot():
    items = "[[items]]\npositions = [[0.5, 1.0], [1.5, 0.5]]\n"
    poses = [(0.5, 1.0, 0.0), (1.5, 1.5, 0.0)]
    shared = BatchWorld(box(items), PROBE, 2, shared=True, task=Gather())
    shared.reset(poses)
    still(shared, 1)
    assert shared.item_present(0).tolist() == [False, True]
    assert shared.item_present(1).tolist() == [False, True]  # the same arena
    apart = BatchWorld(box(items), PROBE, 2, task=Gather())
    apart.reset(poses)
    still(apart, 1)
    assert apart.item_present(0).tolist() == [False, True]
    assert apart.item_present(1).tolist() == [True, True]  # its own copy


def test_explore_rewards_each_new_cell_once():
    # The task's own robot (its slot kernel compiled by the install): PROBE's radius, speed
    # and dt, eight rays (out of reach of the walls here) and the ground sensor.
    task = get_task("explore")
    robot = get_robot(task.robot)
    assert (robot.radius, robot.v_max, robot.dt) == (PROBE.radius, PROBE.v_max, PROBE.dt)
    world = BatchWorld(box(), robot, 1, task=task)
    world.reset([(0.55, 1.05, 0.0)])
    genome = np.zeros((1, world.n_genes))
    genome[0, robot.n_sensors] = 30.0  # output 0's bias: tanh(30) = 1, full speed east
    fitness = world.run_slot(genome, 0, 30)  # 0.02 m a step: from x 0.55 to 1.15
    assert fitness[0] == 6.0  # cells 0.6-0.7, ..., 1.1-1.2: six new ones
    ground = robot.columns["ground"]
    assert world.readings[0, ground] == 1.0  # the cell under it was already visited
    again = world.run_slot(-genome, 0, 30)  # back west over cells it covered last slot
    assert again[0] == 6.0  # a new evaluation: coverage starts anew


@pytest.mark.parametrize("shared", [False, True])
def test_a_slot_with_items_resumes_bit_identical_from_its_state(shared):
    task = get_task("forage")
    world = BatchWorld(task.arena, task.robot, 4, shared=shared, motor_noise=0.1, task=task)
    world.reset(world.arena.poses[:4])
    genomes = np.random.default_rng(5).uniform(-4, 4, (4, world.n_genes))
    world.run_slot(genomes, 10, 150)  # some items eaten, some energy spent
    saved = world.get_state()
    whole = world.run_slot(genomes, 10, 150)
    after = world.get_state()
    world.set_state(saved)
    first = world.run_slot_part(genomes, 10, 0, 70, np.zeros(4))
    middle = world.get_state()
    world.set_state({key: value.copy() for key, value in middle.items()})
    rest = world.run_slot_part(genomes, 10, 70, 160, first)
    np.testing.assert_array_equal(rest, whole)
    for key, value in world.get_state().items():
        np.testing.assert_array_equal(value, after[key], err_msg=key)
    assert not np.array_equal(saved["items"], np.zeros_like(saved["items"]))


def test_arenas_with_items_and_lights_parse():
    items = "[[items]]\npositions = [[1, 1]]\nenergy = 0.5\nregrow = 7\n"
    items += "[[items]]\nrandom = 20\nseed = 3\nradius = 0.02\n"
    lights = "[[lights]]\nposition = [1.8, 1.8]\nintensity = 0.5\nperiod = 8\non = 2\n"
    arena = box(items, lights)
    assert arena.items.shape == (21, 5)
    assert arena.items[0].tolist() == [1.0, 1.0, 0.03, 0.5, 7.0]
    assert arena.free_mask(arena.items[1:, :2], 0.02).all()
    np.testing.assert_array_equal(box(items, lights).items, arena.items)  # its own seed
    assert arena.lights.tolist() == [[1.8, 1.8, 0.5, 2.0, 8.0, 2.0, 0.0]]
    grid = parse_ascii_arena(
        "cell = 0.5\nitem_energy = 0.2\nlight_range = 1.5\n#####\n#1*.#\n#.L.#\n#####\n",
        "grid.txt",
    )
    assert grid.items.tolist() == [[1.25, 1.25, 0.03, 0.2, 0.0]]
    assert grid.lights.tolist() == [[1.25, 0.75, 1.0, 1.5, 0.0, 0.0, 0.0]]


@pytest.mark.parametrize(
    "text,message",
    [
        (
            "[[items]]\npositions = [[1, 1]]\nradius = -0.1\n",
            r"^box.toml: key 'items.radius' \(line 9\): expected a positive number",
        ),
        (
            "[[items]]\npositions = [[2.5, 1]]\n",
            r"^box.toml: key 'items.positions\[0\]' \(line 8\): \(2.5, 1\) is not free space",
        ),
        (
            "[[items]]\nrandom = 5\ncolour = 'red'\n",
            r"^box.toml: key 'items.colour' \(line 9\): unknown key \(expected one of: radius",
        ),
        (
            "[[lights]]\nposition = [1, 1]\nperiod = 4\non = 6\n",
            r"^box.toml: key 'lights.on' \(line 10\): expected at most the period \(4 steps\)",
        ),
        (
            "[[lights]]\nintensity = 1\n",
            r"^box.toml: key 'lights' \(line 7\): missing key 'position'",
        ),
        (
            "[[items]]\nregrow = 1.5\npositions = [[1, 1]]\n",
            r"^box.toml: key 'items.regrow' \(line 8\): expected a whole number of steps",
        ),
    ],
)
def test_bad_items_and_lights_name_the_file_key_line_and_expectation(text, message):
    with pytest.raises(ArenaError, match=message):
        box(text)


def test_bad_ascii_items_name_the_line():
    with pytest.raises(ArenaError, match=r"^g.txt: line 4, column 3: item '\*': \(1.25, 1.25\)"):
        parse_ascii_arena(
            "cell = 0.5\n#####\n#1*##\n#...#\n#####\n".replace(
                "cell = 0.5\n", "cell = 0.5\nitem_radius = 0.3\n"
            ),
            "g.txt",
        )
    with pytest.raises(ArenaError, match=r"^g.txt: line 1: key 'light_period': expected a whole"):
        parse_ascii_arena("light_period = soon\ncell = 0.5\n#####\n#1L.#\n#####\n", "g.txt")
    with pytest.raises(ArenaError, match=r"^g.txt: line 1: unknown key 'item_colour'"):
        parse_ascii_arena("item_colour = red\ncell = 0.5\n#####\n#1*.#\n#####\n", "g.txt")


def test_task_fitness_ranges_and_defaults():
    forage = get_task("forage")
    assert forage.fitness_range(100) == (0.0, 25.0)
    assert forage.energy is not None and forage.robot == "paper-sim-forage"
    assert get_task("explore").fitness_range(60) == (0.0, 60.0)
    assert math.isfinite(get_task("phototaxis").fitness_range(60)[1])
