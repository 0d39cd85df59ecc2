# ruff: noqa: UP031
# A float on the micro:bit board's lines (an overlay, run before journal.py and finish.py,
# which drop it: see m.py).
import struct


def hx(x):
    # a float on the line: the 8 hex digits of its single-precision bits, "-" for None
    if x is None:
        return "-"
    return "%08x" % struct.unpack("<I", struct.pack("<f", x))[0]
