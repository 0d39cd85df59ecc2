# ruff: noqa: F821
# Every line but a run's STEP, on the micro:bit board (an overlay of m.py, run in its
# globals): the first HELLO and a host's, a line that fails its check, INIT, FINISH,
# CLOSE and anything else.
g = b"-" if fields is None else fields[0]
if g == b"HELLO":  # whichever version the host speaks: the board says its own
    gc.collect()  # the smallest free heap so far (-1 under CPython)
    low = min(low, gc.mem_free()) if hasattr(gc, "mem_free") else -1
    send("HELLO mb2 embevo %d" % low)
elif g == b"-":
    send("NAK c")  # the link says: corrupted line
elif g == b"INIT":
    running = False
    cache = None
    todo.append("init.py")  # then make.py and resume.py
elif g == b"CLOSE":
    todo.append("close.py")
elif not g:
    pass  # an empty line
elif not running:
    send("ERR i")  # the link says: no run: INIT first
elif g == b"FINISH":
    todo.append("finish.py")
else:
    send("NAK u")  # the link says: unknown message
g = None  # (the line's first field: nothing of it stays on the heap)
