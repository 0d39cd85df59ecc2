# ruff: noqa: UP031, F821
# The message loop of the micro:bit board (resident, in the board's namespace: see base.py):
# a run's STEP and FINISH, HELLO and a line that fails its check are answered by
# resident code, the rare lines after a reset (init.py), so that nothing is compiled
# after the boot.


def main():
    # The host's lines that came while the board booted go: two lines at once would be
    # more than the UART's 63 bytes (the host asks again when it hears HELLO).
    while uart.any():
        uart.read()
    print()  # the micro:bit's UART starts with a stray byte: end that line
    # the board says who it is first, or READY after the INIT of its boot (init.py)
    f = [b"READY" if running else b"HELLO"]
    while True:
        try:
            g = b"-" if f is None else f[0]  # (None: a line that failed its check)
            if running and g == b"STEP":
                step(f)
            elif running and g == b"FINISH":
                finish()
            elif g == b"-":
                send("NAK c")  # the link says: corrupted line
            elif g == b"HELLO" or g == b"READY":
                # HELLO: whichever version the host speaks, the board says its own;
                # READY: main's first line after the INIT of the boot
                heap()
                if g == b"HELLO":
                    send("HELLO mb3 embevo %d" % low)
                else:
                    send("READY %d %d %d" % (journaled, expected, low))
            elif g:  # (an empty line: nothing)
                # INIT, CLOSE or anything else (rare lines): the line goes to the flash
                # and the board resets; init.py answers it at boot, where its overlays
                # compile on a heap that holds only the algorithm's code yet
                g = open("hil_in", "wb")
                g.write(b" ".join(f))
                g.close()
                __import__("microbit").reset()
        except Exception as e:  # a bad line must not kill the board
            send("ERR " + repr(e).replace("*", " ")[:120])
        s = f = g = None  # nothing of the last line stays on the heap
        while not s or not s.endswith(b"\n"):
            c = uart.readline()  # None: nothing yet; b"": the input has ended (CPython)
            if c == b"":
                return
            if c:
                s = c if s is None else s + c
        s = s.strip(b"\r\n\x00")
        i = s.rfind(b"*")
        f = s[:i].split(b" ")
        # a line that fails its check is None (but an empty one, and a HELLO in
        # whichever version the host speaks)
        try:
            if s and f[0] != b"HELLO":
                if (
                    len(s) != i + 9
                    or int(s[i + 1 :], 16) != int.from_bytes(s[:i], "little") % 4294967291
                ):
                    f = None
        except ValueError:
            f = None
        s = c = None
