# ruff: noqa: UP031, F821, E741
# embevo on a BBC micro:bit v1 (MicroPython 1.9.2, about 9.5 KB of heap): the board side
# of the micro:bit's compact HIL protocol (mb1, docs/hil-protocol.md). This module is the
# resident part: the message loop, the control step (the adapter of embevo.core.adapter,
# its fitness and the perceptron of embevo.core.controller), the line format and the
# core's random generator. main.py imports it and calls main().
#
# Why the rest is in overlays: that firmware compiles every module on the board (it
# imports no .mpy) and its heap holds neither embevo.core nor this whole program. So the
# other parts (INIT, the algorithm's ask and tell, the hall of fame, the journal, FINISH,
# CLOSE) are files of plain statements that `run` compiles when they are needed and
# executes in this module's globals, where all the state lives (no classes, no objects of
# the board's own); their code is dropped when they end. Everything is a global of this
# module: the overlays read and set them by name. `embevo firmware --board microbit` puts
# the files into the hex's filesystem, minified (firmware.py); under CPython they run with
# a stand-in `microbit` module (tests/microbit/standin).
import gc
import struct
from array import array

from microbit import uart

try:
    from math import tanh
except ImportError:  # the micro:bit's math has no tanh
    from math import exp

    def tanh(x):  # exp overflows to inf there: 1.0 and -1.0 at the ends
        return 1.0 - 2.0 / (exp(2.0 * x) + 1.0)


MASK = 0xFFFFFFFF
PRIME = 4294967291  # the prime of the line check, 2**32 - 5
low = 1 << 20  # the smallest free heap seen
running = False  # is there a run (after INIT, until FINISH or CLOSE)?
cache = None  # the answer lines to the last step, sent again if it is asked again
end_line = None
ok = True  # did the last line pass its check?
# The overlays still to run: each is compiled, executed in these globals and dropped
# before the next (an overlay adds the ones that must follow it): one overlay's code at a
# time on the heap, and no compiler nested in another on the micro:bit's small stack.
todo = []
# the generator's state (xoshiro128**, as embevo.core.rng.Rng): an array, so that its
# 32-bit words stay out of the heap between draws
rng = array("I", [0, 0, 0, 0])
spare = None  # the second deviate of the last polar pair


def send(p):
    # one line: the payload, "*", and the payload as a little-endian number modulo PRIME
    print("%s*%08x" % (p, int.from_bytes(bytes(p, "ascii"), "little") % PRIME))


def hx(x):
    # a float on the line: the 8 hex digits of its single-precision bits, "-" for None
    if x is None:
        return "-"
    return "%08x" % struct.unpack("<I", struct.pack("<f", x))[0]


def mem():
    # the smallest free heap so far (after a collection); -1 under CPython
    global low
    gc.collect()
    try:
        low = min(low, gc.mem_free())
    except AttributeError:  # CPython
        low = -1
    return low


def rnd():
    # the core's generator (embevo.core.rng.Rng): two xoshiro128** outputs make a uniform
    # float in [0, 1), (high * 2**27 + low) / 2**53
    s = rng
    for k in (0, 1):
        x = (s[1] * 5) & MASK
        r = ((((x << 7) | (x >> 25)) & MASK) * 9) & MASK
        t = (s[1] << 9) & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        x = s[3]
        s[3] = ((x << 11) | (x >> 21)) & MASK
        if k == 0:
            h = r >> 6
    return (h * 134217728.0 + (r >> 5)) / 9007199254740992.0
