# ruff: noqa: UP031
# embevo on a BBC micro:bit v1 (MicroPython 1.9.2): the board side of the compact HIL
# protocol of the micro:bit (mb1, docs/hil-protocol.md). This module is the part that runs at every
# control step: the line format, the core's random generator, the adapter and fitness of
# embevo.core.adapter and the perceptron of embevo.core.controller.
#
# Why the board program is made of small modules, most of them compiled only when needed:
# that firmware compiles every module on the board (it imports no .mpy) in about 9.4 KB
# of heap, and neither embevo.core nor one module with all of this fits. board.py (the
# message loop, main.py's entry) and this module stay loaded; at a slot boundary the
# board compiles tell.py (the algorithm's tell; hall.py, its hall of fame, when a reign
# ends), journal.py and ask.py (its ask), each into a dictionary that it then drops
# (`load`); init.py (and make.py) and finish.py at INIT and FINISH. The states are plain
# objects (State). `embevo firmware --board
# microbit` strips the comments and puts the modules into the hex (firmware.py); under
# CPython they run with a stand-in `microbit` module (tests/microbit/standin).
import gc
import struct

try:
    from math import tanh
except ImportError:  # the micro:bit's math has no tanh
    from math import exp

    def tanh(x):  # exp overflows to inf there: 1.0 and -1.0 at the ends
        return 1.0 - 2.0 / (exp(2.0 * x) + 1.0)


P = 4294967291  # the prime of the line check, 2**32 - 5


class State:
    # the board's state (the run, set by init; the smallest free heap seen), and the
    # algorithm's (made by init.make, changed by tell.py and ask.py)
    low = 1 << 20
    algo = None
    cache = []  # the answer lines to the last step, sent again if it is asked again


def load(n):
    # the module n (a file n.py beside this one), compiled now into a new dictionary
    g = {}
    exec(open(n + ".py").read(), g)
    return g


def send(p):
    # one line: the payload, "*", and the payload as a little-endian number modulo P
    # (8 hex digits)
    print("%s*%08x" % (p, int.from_bytes(bytes(p, "ascii"), "little") % P))


def hx(x):
    # a float on the line: the 8 hex digits of its single-precision bits, "-" for None
    if x is None:
        return "-"
    return "%08x" % struct.unpack("<I", struct.pack("<f", x))[0]


def mem(b):
    # the smallest free heap so far (after a collection); -1 under CPython
    gc.collect()
    try:
        b.low = min(b.low, gc.mem_free())
    except AttributeError:
        b.low = -1
    return b.low


def q(t):
    # a value of a STEP line: 4 hex digits n, for (n - 32768) / 16384
    return (int(t, 16) - 32768) / 16384.0


def step(b, f):
    # STEP <k> <hex>: the sensor readings then the speeds v and w, 4 hex digits each
    a = b.algo
    k = int(f[1])
    e = b.base + b.steps
    if k == e - 1 and b.cache:
        for t in b.cache:
            send(t)
        return
    ni = b.ni
    if k != e or len(f) != 3 or len(f[2]) != 4 * ni + 8:
        return send("NAK expected step %d" % e)
    v = f[2]
    r = b.r
    for i in range(ni):
        r[i] = q(v[4 * i : 4 * i + 4])
    if b.scoring:
        # the fitness of the move just made: V_t * (1 - V_r) * i, |V| clipped to 1, i the
        # smallest reading (embevo.core.adapter.obstacle_avoidance)
        i = 1.0
        for x in r:
            if x < i:
                i = x
        if i < 0.0:
            i = 0.0
        x = q(v[4 * ni : 4 * ni + 4])
        t = q(v[4 * ni + 4 :])
        x = -x if x < 0.0 else x
        t = -t if t < 0.0 else t
        b.fit += (1.0 if x > 1.0 else x) * (1.0 - (1.0 if t > 1.0 else t)) * i
        b.scoring = False
    end = None
    t = b.t
    if t < 0 or t == b.rec + b.ev:
        if t >= 0:  # the slot is complete; told as the journal keeps it (a single)
            x = struct.unpack("<f", struct.pack("<f", b.fit))[0]
            i = a.kind
            e = load("tell")["tell"](a, x)
            load("journal")["journal"](b, x)
            end = "END %d %d %s %s %s %s %d %s %d" % (
                k,
                a.slots - 1,
                i,
                e,
                hx(x),
                hx(a.sigma),
                a.reevaluations,
                hx(a.champion_fitness),
                mem(b),
            )
        b.w = load("ask")["ask"](a)
        b.fit = 0.0
        t = 0
    if t >= b.rec:
        b.scoring = True
    b.t = t + 1
    b.steps += 1
    # the perceptron: the genome is the weights, output by output, the bias last
    w = b.w
    o = b.o
    e = 0
    for j in range(len(o)):
        x = 0.0
        for i in range(ni):
            x += w[e + i] * r[i]
        x += w[e + ni]
        o[j] = tanh(x)
        e += ni + 1
    t = "OUT %d %d %s" % (k, a.slots, " ".join([hx(x) for x in o]))
    if end is None:
        b.cache = [t]
    else:
        b.cache = [end, t]
        send(end)
    send(t)
