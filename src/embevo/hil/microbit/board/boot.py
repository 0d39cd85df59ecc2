# ruff: noqa: UP031, F821
# The rare lines on the micro:bit board (an overlay, run in the board's namespace at
# boot, by main.py, after the algorithm's modules): main (messages.py) keeps such a line
# (INIT, CLOSE, ...) in the file hil_in and resets the board, so that the overlays that answer
# it compile on a heap that holds only the algorithm's code (and a run's lists go below
# the rest of the board's code). This answers the line, or has init.py take an INIT.
try:
    g = open("hil_in", "rb")
    fields = g.read()  # (split by init.py: 12 small objects would stay in the way)
    g.close()
    os.remove("hil_in")  # (at the next reset the board says HELLO)
except OSError:
    fields = b"-"  # no line: the board says HELLO
g = fields.split(b" ")[0]
if g == b"-":
    pass
elif g == b"CLOSE":  # the host has kept the run: nothing to resume any more
    for g in ("hil_ja", "hil_jb", "hil_sa", "hil_sb"):
        try:
            os.remove(g)
        except OSError:
            pass
    send("CLOSED")
elif g == b"STEP" or g == b"FINISH":
    send("ERR i")  # no run (the board has reset): the link says NORUN
elif g != b"INIT":
    send("NAK u")  # the link says: unknown message
else:
    todo.append("init.py")  # then seed.py, lists.py, make.py, resume.py (restore.py), replay.py
g = None
if not todo:
    fields = None
