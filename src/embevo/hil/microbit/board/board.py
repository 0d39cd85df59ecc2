# ruff: noqa: UP031
# embevo on a BBC micro:bit v1: the board's message loop (main.py's entry; the modules are
# described in step.py). Lines come from the UART, the answers go out by print.
from step import P, State, load, mem, send, step

from microbit import uart


def main():
    b = State()
    print()  # the micro:bit's UART starts with a stray byte: end that line
    hello = "HELLO mb1 embevo %d" % mem(b)
    send(hello)
    while True:
        s = b""
        while not s.endswith(b"\n"):
            c = uart.readline()  # None: nothing yet; b"": the input has ended (CPython)
            if c == b"":
                return
            if c:
                s += c
        s = s.strip(b"\r\n\x00")
        i = s.rfind(b"*")
        f = s[:i].split(b" ")
        if f[0] == b"HELLO":  # the host asks who is there, in whichever version
            send(hello)
            continue
        try:
            ok = len(s) == i + 9 and int(s[i + 1 :], 16) == int.from_bytes(s[:i], "little") % P
        except ValueError:
            ok = False
        if not ok:
            if s:
                send("NAK corrupted line")
            continue
        try:
            if f[0] == b"INIT":
                b.algo = None
                b.cache = []
                e = load("init")["init"](b, f)
                if e:
                    send(e)
                else:
                    load("start")["start"](b)
            elif b.algo is None and f[0] != b"CLOSE":
                send("ERR no run: INIT first")
            elif f[0] == b"STEP":
                step(b, f)
            elif f[0] == b"FINISH":
                load("finish")["finish"](b)
            elif f[0] == b"CLOSE":  # the host has kept the run: nothing to resume any more
                load("journal")["wipe"]()
                b.algo = None
                send("CLOSED")
            else:
                send("NAK unknown message")
        except Exception as e:  # a bad line must not kill the board
            send("ERR " + repr(e).replace("*", " ")[:120])


if __name__ == "__main__":
    main()
