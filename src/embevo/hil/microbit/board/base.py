# ruff: noqa: UP031, F821, E741
# embevo on a BBC micro:bit v1 (MicroPython 1.9.2, about 9.5 KB of heap): the board side
# of the micro:bit's compact HIL protocol (mb3, docs/hil-protocol.md). main.py runs the
# board's modules in its own namespace, where all the state lives (no classes, no objects
# of the board's own). Resident, compiled once at boot: messages.py (the message loop),
# step.py (the control step, the end of a slot), tell.py (tell, the hall of fame), base.py
# (this: the line format, the core's random generator), ask.py (ask), loop.py (FINISH) and
# journal.py (the journal). So a run's slots compile nothing: the heap a run needs is made at INIT and
# stays the same to its end (no compile to fragment it). The rare lines (INIT, CLOSE, ...)
# reset the board and are answered at boot by overlays (boot.py, then for INIT init.py,
# seed.py, lists.py, make.py, resume.py, restore.py, replay.py: files of plain statements,
# compiled one at a time, executed in these globals and dropped), on a heap that holds only the
# algorithm's code yet.
# `embevo firmware --board microbit` puts the files into the hex, minified, and install.py
# copies them into the filesystem at the first boot (firmware.py); under CPython they run
# with a stand-in `microbit` module (tests/microbit/standin).
# Every global costs the board's heap: the namespace's table has room for 53 names
# (tests/microbit/test_board_cpython.py counts them), so the board's own constants are literals
# and its functions' working values locals.
import gc
import math
import os
import struct

from microbit import uart

low = 1 << 20  # the smallest free heap seen
running = False  # is there a run (after INIT, until CLOSE)?
# The overlays still to run (INIT's): each is compiled, executed in these globals and
# dropped before the next, one at a time (no compiler nested in another on the
# micro:bit's small stack).
todo = []
# the generator's state (xoshiro128**, as embevo.core.rng.Rng): an array, so that its
# 32-bit words stay out of the heap between draws
rng = __import__("array").array("I", [0, 0, 0, 0])
check = [0, 1]  # the check of the line being printed (put)


def put(s):
    # a piece of a line, printed, and folded into its check (`check`: the pieces so far
    # as a little-endian number modulo the prime 2**32 - 5, and 256**their length modulo
    # it): a long line never has to be on the heap whole
    c = check
    uart.write(s)
    c[0] = (c[0] + int.from_bytes(bytes(s, "ascii"), "little") * c[1]) % 4294967291
    c[1] = (c[1] << 8 * len(s)) % 4294967291


def send(p):
    # the end of a line (its last piece p): "*" and its check
    put(p)
    uart.write("*%08x\n" % check[0])
    check[0] = 0
    check[1] = 1


def hx(x):
    # a float on the line: the 8 hex digits of its single-precision bits, "-" for None
    if x is None:
        return "-"
    return "%08x" % struct.unpack("<I", struct.pack("<f", x))[0]


def heap():
    # a collection, and the smallest free heap so far (-1 under CPython)
    global low
    gc.collect()
    low = min(low, gc.mem_free()) if hasattr(gc, "mem_free") else -1


def rnd(s=rng, MASK=0xFFFFFFFF):
    # the core's generator (embevo.core.rng.Rng): two xoshiro128** outputs make a uniform
    # float in [0, 1), (high * 2**27 + low) / 2**53. (Flat expressions: each pair of
    # parentheses deepens the parser's stack, which then needs a larger block of heap.
    # The defaults are locals: no global for them.)
    for k in (0, 1):
        x = s[1] * 5 & MASK
        x = x << 7 & MASK | x >> 25
        r = x * 9 & MASK
        t = s[1] << 9 & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        x = s[3]
        s[3] = x << 11 & MASK | x >> 21
        if k == 0:
            h = r >> 6
    return (h * 134217728.0 + (r >> 5)) / 9007199254740992.0
