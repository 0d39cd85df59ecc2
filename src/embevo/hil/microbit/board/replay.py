# ruff: noqa: UP031, F821
# INIT on the micro:bit board, after resume.py (an overlay, run in the board's namespace:
# see base.py): the journal's fitnesses replayed from `opened` (see resume.py); main says
# READY.
try:
    while slots < journaled:
        fitness = opened.read(4)
        fitness = struct.unpack("<f", fitness)[0] if len(fitness) == 4 else None
        if fitness is None or fitness != fitness:  # short, or erased flash (NaN)
            raise ValueError
        ask()
        tell(fitness)
    running = True
except ValueError:  # the other journal file, or none holds the run
    if journal_name == "hil_ja":
        todo.extend(("seed.py", "make.py", "resume.py"))
    else:
        send("ERR r %d" % journaled)  # the link says: cannot resume at slot ...
if opened:
    opened.close()
opened = None
fitness = 0.0
