"""OnlineAdapter: slots of recovery then evaluation, fitness summed only while evaluating."""

import pytest

from embevo.core import (
    OnePlusOneOnline,
    OnlineAdapter,
    Perceptron,
    RestartOnline,
    obstacle_avoidance,
)
from embevo.core.toy import ToyBox


class Recorder:
    """An algorithm stand-in that hands out numbered genomes and records the fitness told."""

    n_genes = 18
    candidate_kind = "challenger"

    def __init__(self):
        self.told = []
        self.asked = 0

    def ask(self):
        self.asked += 1
        return [0.0] * 18

    def tell(self, fitness):
        self.told.append(fitness)
        return "rejected"


def test_fitness_sums_only_the_evaluation_moves():
    algo = Recorder()
    adapter = OnlineAdapter(algo, Perceptron(8, 2), recovery_steps=3, evaluation_steps=2)
    phases = []
    # step k reports the move of step k-1 with translational speed k/10 and readings 1.
    for k in range(11):
        adapter.step([1.0] * 8, k / 10.0, 0.0)
        phases.append(adapter.phase[0])
        assert adapter.slot_ended == (k in (5, 10))
    assert "".join(phases) == "rrreerrreer"
    # slot 1: commands at steps 3, 4 are scored by the reports at steps 4, 5
    assert algo.told == [pytest.approx(0.4 + 0.5), pytest.approx(0.9 + 1.0)]
    assert adapter.last_event == "rejected" and adapter.last_fitness == pytest.approx(1.9)


def test_recovery_only_before_reevaluations():
    algo = OnePlusOneOnline(seed=1, p_reevaluate=0.5)
    adapter = OnlineAdapter(
        algo, Perceptron(8, 2), recovery_steps=4, evaluation_steps=2, recovery="reevaluation"
    )
    lengths = []  # (kind of the slot, steps it lasted)
    adapter.step([0.5] * 8, 0.5, 0.1)
    kind, steps = algo.candidate_kind, 1
    for _ in range(400):
        adapter.step([0.5] * 8, 0.5, 0.1)
        if adapter.slot_ended:
            lengths.append((kind, steps))
            kind, steps = algo.candidate_kind, 0
        steps += 1
    assert {length for kind, length in lengths if kind == "reevaluation"} == {6}
    assert {length for kind, length in lengths if kind != "reevaluation"} == {2}


def test_adapter_matches_a_hand_run_loop_in_the_toy_world():
    algo = RestartOnline(seed=8)
    twin = RestartOnline(seed=8)
    adapter = OnlineAdapter(algo, Perceptron(8, 2), recovery_steps=5, evaluation_steps=7)
    box = ToyBox()
    outputs = adapter.step(box.readings, 0.0, 0.0)
    for _ in range(12 * 30 - 1):
        box.step(outputs[0], outputs[1])
        outputs = adapter.step(box.readings, box.translational, box.rotational)
    # the same slots by hand, each candidate driving a fresh copy of the world's trajectory
    box = ToyBox()
    net = Perceptron(8, 2)
    for _ in range(29):
        net.set_weights(twin.ask())
        fitness = 0.0
        for k in range(12):
            out = net.forward(box.readings)
            box.step(out[0], out[1])
            if k >= 5:
                fitness += obstacle_avoidance(box.translational, box.rotational, box.readings)
        twin.tell(fitness)
    twin.ask()  # the adapter has already asked for the slot it has begun
    assert algo.slots == twin.slots == 29
    assert algo.state_dict() == twin.state_dict()


def test_mismatched_controller_is_refused():
    with pytest.raises(ValueError, match="n_genes"):
        OnlineAdapter(RestartOnline(n_genes=16), Perceptron(8, 2))


@pytest.mark.parametrize(
    "key,value", [("recovery_steps", -1), ("evaluation_steps", 0), ("recovery", "never")]
)
def test_bad_adapter_parameters(key, value):
    with pytest.raises(ValueError, match=key):
        OnlineAdapter(RestartOnline(), Perceptron(8, 2), **{key: value})


def test_perceptron_layout_and_tanh():
    net = Perceptron(2, 2)
    net.set_weights([1.0, 2.0, 0.5, -1.0, 0.0, 0.25])
    out = net.forward([0.1, 0.2])
    import math

    assert out[0] == pytest.approx(math.tanh(0.1 + 0.4 + 0.5))
    assert out[1] == pytest.approx(math.tanh(-0.1 + 0.25))
    with pytest.raises(ValueError, match="6 genes"):
        net.set_weights([0.0] * 5)


@pytest.mark.parametrize(
    "v,w,readings,expected",
    [
        (1.0, 0.0, [1.0, 1.0], 1.0),
        (-0.5, 0.5, [0.8, 0.4], 0.5 * 0.5 * 0.4),
        (2.0, -3.0, [1.0], 0.0),
        (0.5, 0.0, [-0.1], 0.0),
    ],
)
def test_obstacle_avoidance_fitness(v, w, readings, expected):
    assert obstacle_avoidance(v, w, readings) == pytest.approx(expected)
