"""Controllers beyond the perceptron: an MLP (tanh hidden layers) and an Elman network.

Both have the perceptron's interface (`n_weights`, `set_weights(genome)`, `forward(readings)`
returning a reused list of `n_outputs` values in [-1, 1]) and its layout rule: unit by
unit, each unit's incoming weights and then its bias weight (the bias input is 1).

MLP(n_inputs, n_outputs, hidden=[8]) -- layer by layer, inputs -> hidden[0] -> ... ->
outputs, every unit tanh. For a layer of m units fed by k values, unit u's weights are
``genome[base + u*(k+1) : base + (u+1)*(k+1)]`` (k weights, then the bias), and the next
layer starts at ``base + m*(k+1)``. With no hidden layer it is the perceptron.
8 -> [8] -> 2: 9*8 + 9*2 = 90 genes; 8 -> [8, 8] -> 2: 72 + 72 + 18 = 162.

Elman(n_inputs, n_outputs, hidden=[6]) -- one recurrent hidden layer of h units with its
context (the hidden values of the previous step, 0 after a reset):
``hidden[u] = tanh(sum_i w * readings[i] + sum_j w * context[j] + bias)``, then
``outputs[o] = tanh(sum_u w * hidden[u] + bias)``. Hidden unit u's weights come first, at
``genome[u*(n+h+1) : (u+1)*(n+h+1)]``: n input weights, h context weights, the bias; then
output o's at ``h*(n+h+1) + o*(h+1)``: h weights, the bias. 8 -> [6] -> 2: 6*15 + 2*7 = 104.
The context is cleared by `reset()` and by `set_weights` (a new genome starts from rest:
at each slot's start, where its recovery period begins).

Sums run in index order (inputs, then context, then the bias), exactly as the compiled
twins in `embevo.sim` do, so a genome gives the same outputs bit for bit on CPython.
"""

import math
from array import array


def _count(name, value):
    if not isinstance(value, int) or isinstance(value, bool) or value < 1:
        raise ValueError("%s must be an int >= 1, got %r" % (name, value))
    return value


def _sizes(hidden, most):
    # `hidden` as a tuple of layer sizes (ints >= 1), at most `most` of them.
    if isinstance(hidden, int) and not isinstance(hidden, bool):
        hidden = (hidden,)
    if not isinstance(hidden, (list, tuple)) or len(hidden) > most:
        raise ValueError("hidden must be a list of at most %d layer sizes, got %r" % (most, hidden))
    for size in hidden:
        _count("hidden layer size", size)
    return tuple(hidden)


def _dense(weights, base, inputs, n_in, outputs, n_out):
    # outputs[u] = tanh(sum_i w * inputs[i] + bias), unit by unit; returns the next base.
    for u in range(n_out):
        total = 0.0
        for i in range(n_in):
            total += weights[base + i] * inputs[i]
        total += weights[base + n_in]
        outputs[u] = math.tanh(total)
        base += n_in + 1
    return base


class _Network:
    # What the MLP and the Elman network share: the weights and the genome check.

    def _init_weights(self, n_weights):
        self.n_weights = n_weights
        self.weights = array("d", bytes(8 * n_weights))  # zeros, made once
        self._outputs = [0.0] * self.n_outputs  # reused: a step allocates no list

    def set_weights(self, genome):
        """Load a genome (`n_weights` floats) as the weights; the network starts from rest."""
        if len(genome) != self.n_weights:
            raise ValueError(
                "genome must have %d genes for this %s, got %d"
                % (self.n_weights, self.kind, len(genome))
            )
        weights = self.weights
        for k in range(self.n_weights):
            weights[k] = float(genome[k])
        self.reset()

    def reset(self):
        """Clear any state carried from step to step (none in a feed-forward network)."""

    def _check(self, readings):
        if len(readings) != self.n_inputs:
            raise ValueError("expected %d sensor readings, got %d" % (self.n_inputs, len(readings)))


class MLP(_Network):
    """A feed-forward network: tanh hidden layers (`hidden` = their sizes), tanh outputs."""

    kind = "mlp"

    def __init__(self, n_inputs=8, n_outputs=2, hidden=(8,)):
        self.n_inputs = _count("n_inputs", n_inputs)
        self.n_outputs = _count("n_outputs", n_outputs)
        self.hidden = _sizes(hidden, 4)
        sizes = (n_inputs,) + self.hidden + (n_outputs,)
        n_weights = 0
        for k in range(len(sizes) - 1):
            n_weights += (sizes[k] + 1) * sizes[k + 1]
        self._sizes = sizes
        self._layers = [array("d", bytes(8 * size)) for size in self.hidden]
        self._init_weights(n_weights)

    def forward(self, readings):
        """The outputs for these readings; the returned list is reused by the next call."""
        self._check(readings)
        sizes = self._sizes
        layers = self._layers
        inputs = readings
        base = 0
        for k in range(len(layers)):
            base = _dense(self.weights, base, inputs, sizes[k], layers[k], sizes[k + 1])
            inputs = layers[k]
        _dense(self.weights, base, inputs, sizes[-2], self._outputs, self.n_outputs)
        return self._outputs


class Elman(_Network):
    """A simple recurrent network: one tanh hidden layer fed by the inputs and by its own
    previous values (the context), tanh outputs."""

    kind = "elman"

    def __init__(self, n_inputs=8, n_outputs=2, hidden=(6,)):
        self.n_inputs = _count("n_inputs", n_inputs)
        self.n_outputs = _count("n_outputs", n_outputs)
        self.hidden = _sizes(hidden, 4)
        if len(self.hidden) != 1:
            raise ValueError("an Elman network has one hidden layer, got hidden=%r" % (hidden,))
        h = self.hidden[0]
        self._context = array("d", bytes(8 * h))
        self._state = array("d", bytes(8 * h))
        self._init_weights(h * (n_inputs + h + 1) + n_outputs * (h + 1))

    def reset(self):
        """Clear the context: the next step starts from a hidden state of zeros."""
        context = self._context
        for j in range(len(context)):
            context[j] = 0.0

    def forward(self, readings):
        """The outputs for these readings; the context then holds this step's hidden values."""
        self._check(readings)
        weights = self.weights
        n_in = self.n_inputs
        context = self._context
        state = self._state
        h = len(state)
        base = 0
        for u in range(h):
            total = 0.0
            for i in range(n_in):
                total += weights[base + i] * readings[i]
            base += n_in
            for j in range(h):
                total += weights[base + j] * context[j]
            total += weights[base + h]
            state[u] = math.tanh(total)
            base += h + 1
        for j in range(h):
            context[j] = state[j]
        _dense(weights, base, state, h, self._outputs, self.n_outputs)
        return self._outputs


def make_controller(kind="perceptron", n_inputs=8, n_outputs=2, hidden=None):
    """A controller by name: "perceptron", "mlp" (hidden default [8]) or "elman" ([6])."""
    if kind == "perceptron":
        if hidden:
            raise ValueError("a perceptron has no hidden layer, got hidden=%r" % (hidden,))
        from embevo.core.controller import Perceptron

        return Perceptron(n_inputs, n_outputs)
    if kind == "mlp":
        return MLP(n_inputs, n_outputs, (8,) if hidden is None else hidden)
    if kind == "elman":
        return Elman(n_inputs, n_outputs, (6,) if hidden is None else hidden)
    raise ValueError("controller must be 'perceptron', 'mlp' or 'elman', got %r" % (kind,))
