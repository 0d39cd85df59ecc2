"""The compiled controllers against the core's, bit for bit; a user fitness compiled or refused."""

import numpy as np
import pytest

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


FITNESSES = """
import math

from numba import njit


def distance(readings, speeds, pose, start, step):
    return math.hypot(pose[0] - start[0], pose[1] - start[1])


@njit
def late(readings, speeds, pose, start, step):
    return float(step)


def untyped(readings, speeds, pose, start, step):
    return {"a": readings}.get("a").nothing


def wordy(readings, speeds, pose, start, step):
    return "far"
"""


@pytest.fixture
def fitness_module(tmp_path, monkeypatch):
    (tmp_path / "my_fitnesses.py").write_text(FITNESSES)
    monkeypatch.chdir(tmp_path)
    yield "my_fitnesses"
    load_fitness.cache_clear()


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
