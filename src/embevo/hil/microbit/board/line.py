# ruff: noqa: F821
# Every line but a run's STEP, on the micro:bit board (an overlay of m.py, run in its
# globals): the first HELLO and a host's, a line that fails its check, INIT, FINISH,
# CLOSE and anything else.
g = fields[0]
if g == b"HELLO":  # whichever version the host speaks: the board says its own
    send("HELLO mb1 embevo %d" % mem())
elif not ok:
    if line:
        send("NAK corrupted line")
elif g == b"INIT":
    running = False
    cache = None
    todo.append("init.py")  # then make.py and resume.py
elif g == b"CLOSE":
    todo.append("close.py")
elif not running:
    send("ERR no run: INIT first")
elif g == b"FINISH":
    todo.append("finish.py")
else:
    send("NAK unknown message")
