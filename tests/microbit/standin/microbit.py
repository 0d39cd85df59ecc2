"""A stand-in for the micro:bit's `microbit` module: the board program on CPython.

`uart.readline()` reads a line of standard input (b"" at its end); `reset()` starts the
program again in the same process, as the micro:bit's reset does (files survive).
"""

import os
import sys

sys.stdout.reconfigure(line_buffering=True)


class _Uart:
    def readline(self):
        return sys.stdin.buffer.readline()


uart = _Uart()


def reset():
    sys.stdout.flush()
    os.execv(sys.executable, [sys.executable, *sys.argv])
