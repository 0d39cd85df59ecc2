# A 600-slot RestartOnline run driven by OnlineAdapter on a synthetic sensor stream.
# Runs unchanged on CPython and MicroPython; prints the event trace and the final
# champion as the bytes of its floats, so that the two interpreters can be compared bit
# for bit. Usage: restart_run.py [SLOTS] [HALL_SIZE] [CHECKPOINT_EVERY]
# With CHECKPOINT_EVERY = k > 0, every k control steps the adapter's state goes through
# json.dumps / json.loads and the run goes on in a rebuilt adapter, as on a board that
# checkpoints to flash: the output must be the same as without.
import gc
import struct
import sys

from embevo.core.adapter import OnlineAdapter
from embevo.core.controller import Perceptron
from embevo.core.online import RestartOnline

slots = int(sys.argv[1]) if len(sys.argv) > 1 else 600
hall_size = int(sys.argv[2]) if len(sys.argv) > 2 else 16
checkpoint_every = int(sys.argv[3]) if len(sys.argv) > 3 else 0


def hexfloat(x):
    return "".join([f"{b:02x}" for b in struct.pack("<d", x)])


algorithm = RestartOnline(n_genes=18, seed=2009, hall_of_fame_size=hall_size)
adapter = OnlineAdapter(algorithm, Perceptron(8, 2), recovery_steps=60, evaluation_steps=60)
readings = [1.0] * 8
state = 12345  # a 31-bit LCG makes the sensor stream; the commanded speeds are the measured ones
outputs = [0.0, 0.0]
steps = 0
while algorithm.slots < slots:
    for k in range(8):
        state = (state * 1103515245 + 12345) & 0x7FFFFFFF
        readings[k] = (state >> 8) / 8388608.0
    outputs = adapter.step(readings, outputs[0], outputs[1])
    if adapter.slot_ended:
        print(algorithm.slots - 1, adapter.last_event, hexfloat(adapter.last_fitness))
        gc.collect()
    steps += 1
    if checkpoint_every and steps % checkpoint_every == 0:
        # Imported here: a run that never checkpoints never loads these modules.
        import json

        from embevo.core.registry import ALGORITHMS

        text = json.dumps(adapter.state_dict())
        outputs = list(outputs)  # the controller reuses its output list: keep this step's
        adapter = algorithm = None  # the old run's memory is free before the new one is built
        gc.collect()
        adapter = OnlineAdapter.from_state_dict(json.loads(text), Perceptron(8, 2), ALGORITHMS)
        algorithm = adapter.algorithm
        text = None
algorithm.finish()
print("champion", " ".join([hexfloat(g) for g in algorithm.champion]))
print("sigma", hexfloat(algorithm.sigma), "restarts", algorithm.restarts)
for entry in algorithm.hall_of_fame:
    print("hall", hexfloat(entry.score), entry.evaluations, entry.adopted_at, entry.ended_by)
if hasattr(gc, "mem_alloc"):
    gc.collect()
    print("# heap in use", gc.mem_alloc(), file=sys.stderr)
