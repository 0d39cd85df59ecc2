"""A stand-in for the micro:bit's `microbit` module: the board program on CPython.

`uart.readline()` reads a line of standard input (b"" at its end), `uart.write` writes to
standard output; `reset()` starts the program again in the same process, as the
micro:bit's reset does (files survive); and `os.size(name)`, a file's size, is the
micro:bit's.
"""

import os
import sys

sys.stdout.reconfigure(line_buffering=True)
os.size = os.path.getsize  # the micro:bit's os.size(name)


class _Uart:
    def readline(self):
        return sys.stdin.buffer.readline()

    def any(self):
        return 0  # (nothing waits: the pipe has no UART buffer to drain)

    def read(self):
        return None

    def write(self, text):
        sys.stdout.write(text)  # (line buffered: flushed at the end of a line)


uart = _Uart()


def reset():
    sys.stdout.flush()
    os.execv(sys.executable, [sys.executable, *sys.argv])
