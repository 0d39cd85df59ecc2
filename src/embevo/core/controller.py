"""The perceptron controller of docs/algorithms.md, section 4: sensors plus a bias input, tanh outputs.

The genome is the weight vector, output by output: for output o, weights
``genome[o * (n_inputs + 1) : (o + 1) * (n_inputs + 1)]``, the last of which multiplies the
bias input 1. With 8 sensors and 2 outputs, ``w[0..8]`` feed output 0 and ``w[9..17]``
output 1, as in the paper.
"""

import math
from array import array


class Perceptron:
    """A single-layer perceptron: ``outputs[o] = tanh(sum_i w[o, i] * readings[i] + w[o, bias])``."""

    def __init__(self, n_inputs=8, n_outputs=2):
        if not isinstance(n_inputs, int) or n_inputs < 1:
            raise ValueError("n_inputs must be an int >= 1, got %r" % (n_inputs,))
        if not isinstance(n_outputs, int) or n_outputs < 1:
            raise ValueError("n_outputs must be an int >= 1, got %r" % (n_outputs,))
        self.n_inputs = n_inputs
        self.n_outputs = n_outputs
        self.n_weights = (n_inputs + 1) * n_outputs
        # An array, not a list: a list would keep one float object per weight, made anew at
        # every slot wherever the heap has room, and those scattered blocks fragment a
        # board's heap.
        self.weights = array("d", bytes(8 * self.n_weights))  # zeros
        self._outputs = [0.0] * n_outputs  # reused: a control step allocates no list

    def set_weights(self, genome):
        """Load a genome (a sequence of ``n_weights`` floats) as the weights."""
        if len(genome) != self.n_weights:
            raise ValueError(
                "genome must have %d genes for %d inputs and %d outputs, got %d"
                % (self.n_weights, self.n_inputs, self.n_outputs, len(genome))
            )
        weights = self.weights
        for k in range(self.n_weights):
            weights[k] = float(genome[k])

    def forward(self, readings):
        """The outputs for these sensor readings; the returned list is reused by the next call."""
        n_in = self.n_inputs
        if len(readings) != n_in:
            raise ValueError("expected %d sensor readings, got %d" % (n_in, len(readings)))
        weights = self.weights
        outputs = self._outputs
        base = 0
        for o in range(self.n_outputs):
            total = 0.0
            for i in range(n_in):
                total += weights[base + i] * readings[i]
            total += weights[base + n_in]  # bias input = 1
            outputs[o] = math.tanh(total)
            base += n_in + 1
        return outputs
