# ruff: noqa: UP031, F821
# INIT on the micro:bit board, after resume.py (and restore.py, hall.py) (an overlay, run
# in the board's namespace: see base.py): the log's fitnesses replayed from `opened` (see
# resume.py) up to the slot the host resumes at; then snapshot.py; main says READY.
try:
    if opened is False:
        raise ValueError
    while slots < journaled:
        fitness = opened.read(4)
        fitness = struct.unpack("<f", fitness)[0] if len(fitness) == 4 else None
        if fitness is None or not -1e30 < fitness < 1e30:  # short, or erased flash (NaN)
            raise ValueError
        ask()
        tell(fitness)
    running = True
    if journaled > base >> 1:
        todo.append("snapshot.py")
except ValueError:  # the log (or the snapshot) does not hold the run
    send("ERR r %d" % journaled)  # the link says: cannot resume at slot ...
if opened:
    opened.close()
opened = None
fitness = 0.0
