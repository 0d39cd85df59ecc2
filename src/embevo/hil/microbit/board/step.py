# ruff: noqa: UP031, F821
# The control step of the micro:bit board, with the end of a slot (resident, in the
# board's namespace: see base.py).


def step(f):
    # one STEP of a run: STEP <k> <hex>, the readings then the speeds v and w, 4 hex
    # digits each, the fixed-point number (n - 32768) / 16384
    global cache, fitness, slot_step, expected
    k = int(f[1])
    e = expected
    if k == e - 1 and cache:  # the host asks again: the same answer
        for t in cache:
            send(t)
        return
    v = f[2] if len(f) == 3 else b""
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
    if slot_step > recovery:  # a scored step (the step before was past the recovery)
        # the fitness of the move just made: V_t * (1 - V_r) * i, i the smallest reading
        # but not below 0 (as embevo.core.adapter.obstacle_avoidance)
        fitness += r[n_in] * (1 - r[n_in + 1]) * (0 if i < 0 else i)
    c = cache = None
    if slot_step < 0 or slot_step == recovery + evaluation:
        if slot_step >= 0:  # the slot is complete: told as journaled (a single)
            x = struct.unpack("<f", struct.pack("<f", fitness))[0]
            t = tell(x)
            journal(x)
            heap()
            c = "END %d %d %s %s %s %s %d %s %d" % (
                e,
                slots - 1,
                kind,
                t,
                hx(x),
                hx(sigma),
                reevaluations,
                hx(champion_fitness),
                low,
            )
        ask()
        fitness = 0.0
        slot_step = 0
    slot_step += 1
    expected += 1
    # the perceptron: the genome (`pending` until tell) is the weights, output by output,
    # the bias last
    e = 0
    t = "OUT %d %d" % (k, slots)
    for j in range(len(pending) // (n_in + 1)):  # noqa: B007 (the n_out outputs)
        x = 0.0
        for i in range(n_in):
            x += pending[e + i] * r[i]
        # tanh (the micro:bit's math has none; there exp overflows to inf: 1 and -1 at
        # the ends; the weights keep x within +-40, where CPython's exp does not overflow)
        t += " " + hx(1.0 - 2.0 / (math.exp(2.0 * (x + pending[e + n_in])) + 1.0))
        e += n_in + 1
    cache = (t,) if c is None else (c, t)
    for t in cache:
        send(t)
