# ruff: noqa: F821
# The message loop of the micro:bit board (resident, in the board's namespace: see m.py).


def main():
    global fields, line, ok
    print()  # the micro:bit's UART starts with a stray byte: end that line
    fields = [b"HELLO"]  # the board says who it is first
    while True:
        try:
            if not ok or fields[0] != b"STEP" or not running:
                todo.append("line.py")  # HELLO, a bad line, INIT, FINISH, CLOSE...
            else:
                step()
            while todo:
                exec(open(todo.pop(0)).read(), globals())
        except Exception as e:  # a bad line must not kill the board
            send("ERR " + repr(e).replace("*", " ")[:120])
        line = b""
        while not line.endswith(b"\n"):
            c = uart.readline()  # None: nothing yet; b"": the input has ended (CPython)
            if c == b"":
                return
            if c:
                line += c
        line = line.strip(b"\r\n\x00")
        i = line.rfind(b"*")
        fields = line[:i].split(b" ")
        try:
            ok = len(line) == i + 9 and int(line[i + 1 :], 16) == int.from_bytes(
                line[:i], "little"
            ) % PRIME
        except ValueError:
            ok = False
