"""The MLP and Elman controllers: outputs against plain NumPy, layout, the Elman context."""

import math

import numpy as np
import pytest

from embevo.core.controller import Perceptron
from embevo.core.networks import MLP, Elman, make_controller


def numpy_mlp(genome, readings, sizes):
    """The documented layout: layer by layer, each unit's weights then its bias."""
    x = np.asarray(readings, dtype=np.float64)
    base = 0
    for n_in, n_out in zip(sizes[:-1], sizes[1:], strict=True):
        block = np.asarray(genome[base : base + n_out * (n_in + 1)]).reshape(n_out, n_in + 1)
        x = np.tanh(block[:, :n_in] @ x + block[:, n_in])
        base += n_out * (n_in + 1)
    assert base == len(genome)
    return x


def numpy_elman(genome, sequence, n_in, h, n_out):
    g = np.asarray(genome)
    hidden = g[: h * (n_in + h + 1)].reshape(h, n_in + h + 1)
    out = g[h * (n_in + h + 1) :].reshape(n_out, h + 1)
    context = np.zeros(h)
    outputs = []
    for readings in sequence:
        context = np.tanh(
            hidden[:, :n_in] @ readings + hidden[:, n_in : n_in + h] @ context + hidden[:, -1]
        )
        outputs.append(np.tanh(out[:, :h] @ context + out[:, h]))
    return outputs


@pytest.mark.parametrize("hidden", [[8], [8, 8], [3, 5, 4]])
def test_mlp_outputs_match_numpy(hidden):
    rng = np.random.default_rng(1)
    net = MLP(n_inputs=8, n_outputs=2, hidden=hidden)
    sizes = [8, *hidden, 2]
    assert net.n_weights == sum((a + 1) * b for a, b in zip(sizes[:-1], sizes[1:], strict=True))
    for _ in range(20):
        genome = rng.uniform(-4, 4, net.n_weights)
        readings = rng.uniform(0, 1, 8)
        net.set_weights(genome)
        assert np.allclose(
            net.forward(list(readings)), numpy_mlp(genome, readings, sizes), atol=1e-12
        )


def test_elman_outputs_match_numpy_and_its_context_resets_with_a_genome():
    rng = np.random.default_rng(2)
    net = Elman(n_inputs=8, n_outputs=2, hidden=[6])
    assert net.n_weights == 6 * (8 + 6 + 1) + 2 * (6 + 1) == 104
    genome = rng.uniform(-2, 2, net.n_weights)
    sequence = rng.uniform(0, 1, (15, 8))
    expected = numpy_elman(genome, sequence, 8, 6, 2)
    for _ in range(2):  # the second time, set_weights must have cleared the context
        net.set_weights(genome)
        got = [list(net.forward(list(r))) for r in sequence]
        assert np.allclose(got, expected, atol=1e-12)
    # The recurrence matters: the same readings twice give different outputs.
    net.set_weights(genome)
    first = list(net.forward(list(sequence[0])))
    assert list(net.forward(list(sequence[0]))) != first
    net.reset()
    assert list(net.forward(list(sequence[0]))) == first


def test_mlp_without_hidden_layers_is_the_perceptron():
    rng = np.random.default_rng(3)
    genome = list(rng.uniform(-4, 4, 18))
    readings = list(rng.uniform(0, 1, 8))
    mlp, perceptron = MLP(8, 2, hidden=[]), Perceptron(8, 2)
    mlp.set_weights(genome)
    perceptron.set_weights(genome)
    assert mlp.forward(readings) == perceptron.forward(readings)  # bit for bit


def test_make_controller_and_bad_arguments():
    assert make_controller("perceptron").n_weights == 18
    assert make_controller("mlp").n_weights == 90
    assert make_controller("mlp", hidden=[8, 8]).n_weights == 162
    assert make_controller("elman").n_weights == 104
    for kind, hidden, message in [
        ("lstm", None, "controller must be"),
        ("elman", [6, 6], "one hidden layer"),
        ("mlp", [0], "hidden layer size must be an int >= 1"),
        ("mlp", "8", "hidden must be a list"),
        ("perceptron", [4], "no hidden layer"),
    ]:
        with pytest.raises(ValueError, match=message):
            make_controller(kind, hidden=hidden)
    with pytest.raises(ValueError, match="genome must have 90 genes"):
        make_controller("mlp").set_weights([0.0] * 18)
    with pytest.raises(ValueError, match="expected 8 sensor readings"):
        make_controller("elman").forward([1.0] * 7)
    assert math.isfinite(make_controller("elman").forward([1.0] * 8)[0])


def test_an_elman_controller_starts_each_slot_from_rest_in_the_adapter():
    from embevo.core import OnePlusOneOnline, OnlineAdapter

    net = Elman(8, 2, hidden=[6])
    algorithm = OnePlusOneOnline(n_genes=net.n_weights, seed=4)
    adapter = OnlineAdapter(algorithm, net, recovery_steps=3, evaluation_steps=4)
    readings = [0.5] * 8
    fresh = Elman(8, 2, hidden=[6])
    starts = 0
    for step in range(7 * 5):
        out = list(adapter.step(readings, 0.3, 0.1))
        if step % 7 == 0:  # where a slot, and its recovery period, begins
            fresh.set_weights(net.weights)
            assert out == list(fresh.forward(readings))
            starts += 1
    assert starts == 5
