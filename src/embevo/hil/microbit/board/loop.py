# ruff: noqa: F821
# The message loop of the micro:bit board (resident, in the board's namespace: see m.py).


def main():
    global fields
    # The host's lines that came while the board booted go: two lines at once would be
    # more than the UART's 63 bytes (the host asks again when it hears HELLO).
    while uart.any():
        uart.read()
    print()  # the micro:bit's UART starts with a stray byte: end that line
    fields = [b"HELLO"]  # the board says who it is first
    while True:
        try:
            if fields is None or fields[0] != b"STEP" or not running:
                todo.append("line.py")  # HELLO, a bad line, INIT, FINISH, CLOSE...
            else:
                step()
            while todo:
                gc.collect()  # the compiler then starts in the heap's lowest hole
                exec(source(todo.pop(0)), globals())
        except Exception as e:  # a bad line must not kill the board
            send("ERR " + repr(e).replace("*", " ")[:120])
        s = b""
        while not s.endswith(b"\n"):
            c = uart.readline()  # None: nothing yet; b"": the input has ended (CPython)
            if c == b"":
                return
            if c:
                s += c
        s = s.strip(b"\r\n\x00")
        i = s.rfind(b"*")
        fields = s[:i].split(b" ")
        # a line that fails its check is None (but an empty one, and a HELLO in
        # whichever version the host speaks)
        try:
            if s and fields[0] != b"HELLO":
                if len(s) != i + 9 or int(s[i + 1 :], 16) != int.from_bytes(s[:i], "little") % PRIME:
                    fields = None
        except ValueError:
            fields = None
        s = c = None  # nothing of the line stays in the compiler's way
