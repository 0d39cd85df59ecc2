# The first 1000 values of each of the Rng's streams, as exact bits, on any interpreter.
# Usage: rng_values.py [SEED]
import struct
import sys

from embevo.core.rng import Rng


def hexfloat(x):
    return "".join([f"{b:02x}" for b in struct.pack("<d", x)])


seed = int(sys.argv[1]) if len(sys.argv) > 1 else 2009
rng = Rng(seed)
for _ in range(1000):
    print("u32", rng.next_u32())
for _ in range(1000):
    print("random", hexfloat(rng.random()))
for _ in range(1000):
    print("gauss", hexfloat(rng.gauss(0.5, 2.0)))
print("state", rng.get_state()[:4])
