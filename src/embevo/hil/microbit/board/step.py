# ruff: noqa: UP031, F821
# The control step of the micro:bit board (resident, in the board's namespace: see m.py).
import struct


def step():
    # one STEP of a run
    global cache, fields, fitness, scoring, slot_step, steps
    # STEP <k> <hex>: the readings then the speeds v and w, 4 hex digits each,
    # the fixed-point number (n - 32768) / 16384
    k = int(fields[1])
    e = base + steps
    if k == e - 1 and cache:  # the host asks again: the same answer
        for t in cache:
            send(t)
        return
    v = fields[2] if len(fields) == 3 else b""
    if k != e or len(v) != 4 * n_in + 8:
        send("NAK s %d" % e)  # the link says: expected step e
        return
    # `readings`: the n_in readings, then |V_t| and |V_r| clipped to 1 (integer constants
    # where they give the same floats: on that firmware a float constant takes more
    # bytecode than a small integer)
    r = readings
    i = 1  # the smallest reading, at most 1
    for j in range(n_in + 2):
        x = (int(v[4 * j : 4 * j + 4], 16) - 32768) / 16384
        if j >= n_in:
            x = -x if x < 0 else x
            x = 1 if x > 1 else x
        elif x < i:
            i = x
        r[j] = x
    if scoring:
        # the fitness of the move just made: V_t * (1 - V_r) * i, i the smallest reading
        # but not below 0 (as embevo.core.adapter.obstacle_avoidance)
        fitness += r[n_in] * (1 - r[n_in + 1]) * (0 if i < 0 else i)
    cache = None
    if slot_step < 0 or slot_step == recovery + evaluation:
        cache = fields = v = None  # out of the compiler's way
        if slot_step >= 0:  # the slot is complete: told as journaled (a single)
            fitness = struct.unpack("<f", struct.pack("<f", fitness))[0]
            todo.extend(("tell.py", "ask.py", "journal.py", "end.py"))
        else:
            todo.append("ask.py")
        while todo:
            gc.collect()  # the compiler then starts in the heap's lowest hole
            exec(source(todo.pop(0)), globals())
        fitness = 0.0
        slot_step = 0
    scoring = slot_step >= recovery
    slot_step += 1
    steps += 1
    # the perceptron: the genome (`pending` until tell) is the weights,
    # output by output, the bias last
    e = 0
    t = "OUT %d %d" % (k, slots)
    for j in range(n_out):
        x = 0.0
        for i in range(n_in):
            x += pending[e + i] * r[i]
        # a single's 8 hex digits (unpack's tuple is the format's argument)
        t += " %08x" % struct.unpack("<I", struct.pack("<f", tanh(x + pending[e + n_in])))
        e += n_in + 1
    cache = (t,) if cache is None else (cache, t)
    for t in cache:
        send(t)
