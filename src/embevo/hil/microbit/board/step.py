# ruff: noqa: UP031, F821
# The control step of the micro:bit board (resident, in the board's namespace: see m.py).
import struct


def step():
    # one STEP of a run
    global cache, fields, fit, fitness, scoring, slot_step, steps, weights, end_line, step_no
    global line
    # STEP <k> <hex>: the readings then the speeds v and w, 4 hex digits each,
    # the fixed-point number (n - 32768) / 16384
    step_no = k = int(fields[1])
    e = base + steps
    if k == e - 1 and cache:  # the host asks again: the same answer
        for t in cache:
            send(t)
    elif k != e or len(fields) != 3 or len(fields[2]) != 4 * n_in + 8:
        send("NAK expected step %d" % e)
    else:
        # (integer constants where they give the same floats: on that
        # firmware a float constant takes more bytecode than a small integer)
        v = fields[2]
        r = readings
        i = 1  # the smallest reading, at most 1
        for j in range(n_in + 2):
            x = (int(v[4 * j : 4 * j + 4], 16) - 32768) / 16384
            if j < n_in:
                r[j] = x
                if x < i:
                    i = x
            else:  # the speeds, |V| clipped to 1
                x = -x if x < 0 else x
                x = 1 if x > 1 else x
                f = x if j == n_in else f * (1 - x)
        if scoring:
            # the fitness of the move just made: V_t * (1 - V_r) * i, i the
            # smallest reading but not below 0 (as
            # embevo.core.adapter.obstacle_avoidance)
            fitness += f * (0 if i < 0 else i)
        end_line = None
        if slot_step < 0 or slot_step == recovery + evaluation:
            cache = fields = line = None  # out of the overlays' way
            if slot_step >= 0:  # the slot is complete: told as journaled
                fit = struct.unpack("<f", struct.pack("<f", fitness))[0]
                todo.extend(("tell.py", "journal.py"))  # and the END line
            todo.append("ask.py")
            while todo:
                exec(open(todo.pop(0)).read(), globals())
            weights = pending
            fitness = 0.0
            slot_step = 0
        scoring = slot_step >= recovery
        slot_step += 1
        steps += 1
        # the perceptron: the genome is the weights, output by output, the
        # bias last
        e = 0
        t = "OUT %d %d" % (k, slots)
        for j in range(n_out):
            x = 0.0
            for i in range(n_in):
                x += weights[e + i] * r[i]
            x = struct.unpack("<I", struct.pack("<f", tanh(x + weights[e + n_in])))
            t += " %08x" % x
            e += n_in + 1
        cache = (t,) if end_line is None else (end_line, t)
        for t in cache:
            send(t)
