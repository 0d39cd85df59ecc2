# The MLP and Elman controllers on random genomes and readings, outputs as exact bits.
import struct

from embevo.core.networks import make_controller
from embevo.core.rng import Rng


def hexfloat(x):
    return "".join([f"{b:02x}" for b in struct.pack("<d", x)])


rng = Rng(11)
for kind, hidden in (("mlp", [8]), ("mlp", [8, 8]), ("elman", [6])):
    net = make_controller(kind, 8, 2, hidden)
    for trial in range(3):
        net.set_weights([rng.uniform(-4.0, 4.0) for _ in range(net.n_weights)])
        for step in range(20):
            out = net.forward([rng.random() for _ in range(8)])
            print(kind, len(hidden), trial, step, hexfloat(out[0]), hexfloat(out[1]))
