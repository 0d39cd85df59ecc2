"""The compiled controllers against the core's, bit for bit; a user fitness compiled or refused."""

import sys

import numpy as np
import pytest

import user_fitnesses
from embevo.core.networks import make_controller
from embevo.errors import EmbevoError
from embevo.sim.controllers import context_width, control_batch, controller_spec, spec_genes
from embevo.sim.user_fitness import load_fitness, obstacle_avoidance

CASES = [("perceptron", None), ("mlp", [8]), ("mlp", [8, 8]), ("mlp", [3, 7, 5]), ("elman", [6])]


@pytest.mark.parametrize("kind, hidden", CASES)
def test_the_compiled_controller_gives_the_cores_outputs_bit_for_bit(kind, hidden):
    rng = np.random.default_rng(7)
    spec = controller_spec(kind, 8, 2, hidden)
    core = make_controller(kind, 8, 2, hidden)
    assert spec_genes(spec) == core.n_weights
    for _ in range(5):  # random genomes, each over a sequence of random readings
        genome = rng.uniform(-4, 4, (1, core.n_weights))
        core.set_weights(list(genome[0]))
        context = np.zeros((1, context_width(spec)))
        for _ in range(25):
            readings = rng.uniform(0, 1, (1, 8))
            compiled = control_batch(genome, readings, spec, context)[0]
            assert compiled.tolist() == list(core.forward(list(readings[0])))


@pytest.mark.parametrize(
    "kind, hidden, message",
    [
        ("perceptron", [4], "no hidden layer"),
        ("elman", [6, 6], "one hidden layer"),
        ("mlp", [], "1 to 4 hidden layers"),
        ("mlp", [8, 0], "from 1 to 256"),
        ("gru", None, "controller must be one of"),
    ],
)
def test_bad_controllers_are_refused(kind, hidden, message):
    with pytest.raises(EmbevoError, match=message):
        controller_spec(kind, 8, 2, hidden)


@pytest.fixture
def fitness_module(tmp_path, monkeypatch):
    (tmp_path / f"{user_fitnesses.NAME}.py").write_text(user_fitnesses.SOURCE)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("EMBEVO_PLUGINS", str(tmp_path))  # never searched unasked
    yield user_fitnesses.NAME
    load_fitness.cache_clear()
    sys.modules.pop(user_fitnesses.NAME, None)


def test_a_user_fitness_is_compiled(fitness_module):
    readings, speeds = np.full(8, 0.5), np.array([0.5, 0.2])
    pose, start = np.array([3.0, 4.0, 0.0]), np.zeros(3)
    assert load_fitness("my_fitnesses:distance")(readings, speeds, pose, start, 0) == 5.0
    assert load_fitness("my_fitnesses:late")(readings, speeds, pose, start, 7) == 7.0
    paper = load_fitness("obstacle-avoidance")
    assert paper is obstacle_avoidance
    assert paper(readings, speeds, pose, start, 0) == pytest.approx(0.5 * 0.8 * 0.5)


@pytest.mark.parametrize(
    "path, message",
    [
        (
            "my_fitnesses:untyped",
            r"is not numba-compilable .*Unknown attribute 'nothing'.*line \d+",
        ),
        ("my_fitnesses:wordy", "returns .*str.*, expected a float"),
        ("my_fitnesses:absent", "module 'my_fitnesses' has no function 'absent'"),
        ("no_such_module:f", "no module named 'no_such_module'"),
        ("distance", "expected 'obstacle-avoidance' or 'module:function'"),
    ],
)
def test_a_bad_user_fitness_is_refused_in_one_line(fitness_module, path, message):
    with pytest.raises(EmbevoError, match=message) as error:
        load_fitness(path)
    assert "\n" not in str(error.value)


@pytest.mark.parametrize("kind, hidden", [("perceptron", None), ("mlp", [8, 8]), ("elman", [6])])
def test_the_slot_kernel_drives_the_robot_as_the_core_controller_does(kind, hidden):
    """Two slots in compiled code, then the same two slots stepped from Python with the core's
    controller (MicroPython's code, run by CPython): the same poses and fitness, bit for bit.
    The core's network is set at each slot's start, as the on-board adapter does: so the
    compiled Elman network clears its context there too. (The stepped world is given the
    core's outputs: its step, which calls no controller, is the default world's, compiled
    by the install.)"""
    from embevo.sim import BatchWorld

    rng = np.random.default_rng(5)
    poses = [[0.3, 1.0, 1.0], [0.8, 2.7, 0.0]]
    slot = BatchWorld("maze", "paper-sim", 2, controller=kind, hidden=hidden, motor_noise=0.05)
    stepped = BatchWorld("maze", "paper-sim", 2, motor_noise=0.05)
    slot.reset(poses)
    stepped.reset(poses)
    nets = [make_controller(kind, 8, 2, hidden) for _ in range(2)]
    for _ in range(2):
        genomes = rng.uniform(-4, 4, (2, slot.n_genes))
        fit = slot.run_slot(genomes, 4, 6)
        for net, genome in zip(nets, genomes, strict=True):
            net.set_weights(list(genome))
        total = np.zeros(2)
        for step in range(10):
            readings = stepped.readings
            outputs = np.array(
                [list(net.forward(list(r))) for net, r in zip(nets, readings, strict=True)]
            )
            _, _, rewards = stepped.step(outputs)
            total += rewards if step >= 4 else 0.0
        assert np.array_equal(slot.poses, stepped.poses)
        assert np.array_equal(fit, total)


def test_a_genome_of_the_wrong_length_for_the_controller_is_refused():
    from embevo.sim import BatchWorld

    world = BatchWorld("maze", "paper-sim", 1, controller="mlp")
    world.reset([[0.3, 1.0, 1.0]])
    with pytest.raises(EmbevoError, match=r"expected shape \(1, 90\) for the mlp"):
        world.run_slot(np.zeros((1, 18)), 1, 1)


def test_a_user_fitness_drives_the_slot_path_and_the_gymnasium_face(fitness_module):
    import gymnasium

    from embevo.sim import BatchWorld

    poses = [[0.3, 1.0, 1.0], [1.5, 0.3, 3.0]]
    # an Elman network: the pair of test_algorithms' user run, compiled once for both
    world = BatchWorld("maze", "paper-sim", 2, controller="elman", fitness="my_fitnesses:distance")
    genomes = np.random.default_rng(1).uniform(-4, 4, (2, world.n_genes))
    world.reset(poses)
    fit, trajectory = world.run_slot(genomes, 3, 5, trajectory=True)
    start = trajectory[:, 3, :2]  # where the evaluation period began
    expected = np.hypot(*(trajectory[:, 4:, :2] - start[:, None, :]).transpose(2, 0, 1)).sum(axis=1)
    assert np.allclose(fit, expected, rtol=0, atol=1e-12) and np.all(fit > 0)
    late = BatchWorld("maze", "paper-sim", 2, fitness="my_fitnesses:late")
    late.reset(poses)
    still = np.zeros((2, late.n_genes))
    assert late.run_slot(still, 3, 5).tolist() == [sum(range(5))] * 2  # step counts from 0
    env = gymnasium.make("embevo/Maze-v0", start="4", fitness="my_fitnesses:distance")
    _, info = env.reset(seed=0)
    origin = info["pose"][:2]
    for _ in range(5):
        _, reward, _, _, info = env.step(np.array([1.0, 0.2], dtype=np.float32))
        assert reward == pytest.approx(float(np.hypot(*(info["pose"][:2] - origin))), abs=1e-12)
    env.close()


PROCESS = """
import json, sys
import numpy as np
from embevo.sim import BatchWorld
from embevo.sim.controllers import cache_name
from embevo.sim.user_fitness import load_fitness
world = BatchWorld("maze", "paper-sim", 2, controller="elman", fitness=sys.argv[1])
world.reset([[0.3, 1.0, 1.0], [0.8, 2.7, 0.0]])
fit = world.run_slot(np.full((2, world.n_genes), 0.3), 2, 3)
stats = world._drivers.slot_independent.stats
name = cache_name(world._spec, load_fitness(sys.argv[1]))
print(json.dumps([fit.tolist(), len(stats.cache_hits), len(stats.cache_misses), stats.cache_path, name]))
"""


@pytest.fixture
def new_process(tmp_path):
    """Runs an Elman slot with a fitness in a new process: its fitness, numba's cache hits and
    misses for the slot driver; removes the cache files it made."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    made = []

    def run(fitness):
        done = subprocess.run(
            [sys.executable, "-c", PROCESS, fitness],
            cwd=tmp_path,
            env={**os.environ, "EMBEVO_PLUGINS": str(tmp_path)},  # its module's folder
            capture_output=True,
            text=True,
            check=True,
        )
        fit, hits, misses, folder, name = json.loads(done.stdout.splitlines()[-1])
        made.append((Path(folder), name))
        return fit, hits, misses

    yield run
    for folder, name in made:
        for path in folder.glob(f"*{name}*"):
            path.unlink()


def test_a_second_process_loads_the_drivers_from_disk_and_an_edit_recompiles(tmp_path, new_process):
    """The drivers of an Elman controller with a user's fitness are compiled once and then
    found in numba's disk cache by the next process; editing the fitness's file changes the
    cache's name for them, so the next process compiles (and runs) the new fitness."""
    import uuid

    task = tmp_path / "cached_task.py"
    tag = f"# {uuid.uuid4()}: a source no earlier test run has cached\n"
    task.write_text(
        tag + "def score(readings, speeds, pose, start, step):\n    return step + 0.5\n"
    )
    assert new_process("cached_task:score") == ([0.5 + 1.5 + 2.5] * 2, 0, 1)
    assert new_process("cached_task:score") == ([4.5] * 2, 1, 0)
    task.write_text(
        tag + "def score(readings, speeds, pose, start, step):\n    return 2.0 * step\n"
    )
    assert new_process("cached_task:score") == ([6.0] * 2, 0, 1)


def test_the_cache_name_follows_the_controller_and_the_fitness_source(fitness_module):
    from embevo.sim.controllers import cache_name

    elman, mlp = controller_spec("elman", 8, 2, [6]), controller_spec("mlp", 8, 2, [6])
    names = {cache_name(elman, None), cache_name(mlp, None)}
    names.add(cache_name(elman, load_fitness("my_fitnesses:distance")))
    names.add(cache_name(elman, load_fitness("my_fitnesses:late")))
    assert len(names) == 4
    assert all(name.isidentifier() for name in names)
    assert cache_name(elman, None) == cache_name(controller_spec("elman", 8, 2, [6]), None)


@pytest.mark.parametrize("shared", [False, True])
def test_an_elman_slot_run_in_pieces_equals_the_whole_slot(shared):
    """The context lives on from piece to piece of a slot (it is cleared only at the slot's
    first piece): the pieces end bit for bit where the whole slot does, and so does the next
    slot, which starts from a cleared context in both."""
    from embevo.sim import BatchWorld

    n = 3
    rng = np.random.default_rng(4)
    poses = [[0.3, 1.0, 1.0], [0.8, 2.7, 0.0], [1.5, 0.3, 3.0]]
    kwargs = {"controller": "elman", "shared": shared, "sensor_noise": 0.05, "motor_noise": 0.1}
    whole = BatchWorld("maze", "paper-sim", n, noise_seeds=[1, 2, 3], **kwargs)
    parts = BatchWorld("maze", "paper-sim", n, noise_seeds=[1, 2, 3], **kwargs)
    whole.reset(poses)
    parts.reset(poses)
    for _ in range(2):
        genomes = rng.uniform(-4, 4, (n, whole.n_genes))
        fit, traj = whole.run_slot(genomes, 5, 12, trajectory=True)
        sums, pieces = np.zeros(n), []
        for start, stop in ((0, 2), (2, 2), (2, 9), (9, 17)):
            sums, t = parts.run_slot_part(genomes, 5, start, stop, sums, trajectory=True)
            pieces.append(t[:, 1:])
        assert np.array_equal(sums, fit) and np.any(fit > 0)
        assert np.array_equal(np.concatenate(pieces, axis=1), traj[:, 1:])
        assert np.array_equal(parts.readings, whole.readings)


def test_the_controller_bench_times_each_controller_and_its_part_per_weight():
    from embevo.sim.controller_bench import CONTROLLERS, controller_costs

    costs = controller_costs(n_robots=4, min_time=0.01, repeats=2)
    conditions = costs.pop("conditions")
    assert conditions["robots"] == 4 and conditions["repeats"] == 2
    assert (
        list(costs)
        == ["perceptron", "mlp-8", "mlp-8x8", "elman-6"]
        == [
            kind + ("-" + "x".join(map(str, hidden)) if hidden else "")
            for kind, hidden in CONTROLLERS
        ]
    )
    assert [row["genes"] for row in costs.values()] == [18, 90, 162, 104]
    for row in costs.values():
        assert 0 < row["controller_ns_per_robot_step"] < row["slot_ns_per_robot_step"]
        low, high = row["slot_range"]
        assert low <= row["slot_ns_per_robot_step"] <= high
        assert row["controller_ns_per_weight"] == pytest.approx(
            row["controller_ns_per_robot_step"] / row["genes"], abs=5e-3
        )
    assert costs["perceptron"]["per_weight_vs_perceptron"] == 1.0
