# A 600-slot RestartOnline run driven by OnlineAdapter on a synthetic sensor stream.
# Runs unchanged on CPython and MicroPython; prints the event trace, the final champion and
# the hall of fame with every float as its 8 bytes, so that the two interpreters can be
# compared bit for bit. Usage: restart_run.py [SLOTS] [HALL_SIZE] [CHECKPOINT_EVERY]
# With CHECKPOINT_EVERY = k > 0, every k control steps the adapter's state goes through
# json.dumps / json.loads and the run goes on in a rebuilt adapter; with k < 0, every -k
# steps it goes through json.dump / json.load and a file, as on a board that checkpoints
# to flash (no whole JSON text in memory). The output must be the same as without.
#
# Heap: this script is compiled on the board, and every name in it is interned there, so it
# reuses the core's names and MicroPython's built-in ones (value, index, state, text).
#
# The biggest module is imported first: a `.py` module is compiled on the heap, and the
# fewer other modules are resident by then, the lower the peak (54 KB instead of 60).
import binascii  # noqa: I001 (the order of this block is on purpose)
import gc
import struct
import sys

from embevo.core.online import RestartOnline
from embevo.core.adapter import OnlineAdapter
from embevo.core.controller import Perceptron


def hexfloat(value):
    return binascii.hexlify(struct.pack("<d", value)).decode()


argv = sys.argv + [0, 0, 0, 0]
slots = int(argv[1]) or 600
size = int(argv[2]) or 16  # of the hall of fame
every = int(argv[3])  # control steps between checkpoints (0: none; < 0: through a file)
algorithm = RestartOnline(n_genes=18, seed=2009, hall_of_fame_size=size)
adapter = OnlineAdapter(algorithm, Perceptron(8, 2), recovery_steps=60, evaluation_steps=60)
readings = [1.0] * 8
state = 12345  # a 31-bit LCG makes the sensor stream; the commanded speeds are the measured ones
outputs = [0.0, 0.0]
steps = 0
while algorithm.slots < slots:
    for index in range(8):
        state = (state * 1103515245 + 12345) & 0x7FFFFFFF
        readings[index] = (state >> 8) / 8388608.0
    outputs = adapter.step(readings, outputs[0], outputs[1])
    if adapter.slot_ended:
        print(algorithm.slots - 1, adapter.last_event, hexfloat(adapter.last_fitness))
        gc.collect()
    steps += 1
    if every and steps % every == 0:
        import json  # here: a run that never checkpoints never loads it

        if every > 0:
            text = json.dumps(adapter.state_dict())
        else:
            with open("checkpoint.json", "w") as text:
                json.dump(adapter.state_dict(), text)
        outputs = list(outputs)  # the controller reuses its output list: keep this step's
        adapter = algorithm = None  # the old run's memory is free before the new one is built
        gc.collect()
        if every > 0:
            text = json.loads(text)
        else:
            with open("checkpoint.json") as text:
                text = json.load(text)
        adapter = OnlineAdapter.from_state_dict(
            text, Perceptron(8, 2), {RestartOnline.algorithm_name: RestartOnline}
        )
        algorithm = adapter.algorithm
        text = None
        gc.collect()
algorithm.finish()
print("champion", end="")
for value in algorithm.champion:  # one at a time: a joined line would be one more big object
    print("", hexfloat(value), end="")
print()
print("sigma", hexfloat(algorithm.sigma), "restarts", algorithm.restarts)
for entry in algorithm.hall_of_fame:
    print(
        "hall_of_fame", hexfloat(entry.score), entry.evaluations, entry.adopted_at, entry.ended_by
    )
if hasattr(gc, "mem_alloc"):
    gc.collect()
    print("# heap in use", gc.mem_alloc(), file=sys.stderr)
