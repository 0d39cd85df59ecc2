# ruff: noqa: F821
# INIT on the micro:bit board, after init.py and make.py (an overlay of m.py, run in its
# globals): to resume at slot S, the first S fitnesses of the journal (journal.py) are
# replayed through ask and tell, one slot per run of this overlay, which gives the same
# state as the uninterrupted run because the algorithm is deterministic. Each of the two
# journal files is tried in turn, on a new algorithm.
try:
    if h is None:
        journal_name = "hil_ja" if journal_name == "hil_jb" else "hil_jb"
        if journaled:
            h = open(journal_name, "rb")
            if h.read(len(head)) != head:
                raise ValueError
    if slots < journaled:
        fitness = h.read(4)
        fitness = struct.unpack("<f", fitness)[0] if len(fitness) == 4 else None
        if fitness is None or fitness != fitness:  # short, or erased flash (NaN)
            raise ValueError
        todo.extend(("ask.py", "tell.py", "resume.py"))
    else:
        if h:
            h.close()
        h = None
        running = True
        gc.collect()  # the smallest free heap so far (-1 under CPython)
        low = min(low, gc.mem_free()) if hasattr(gc, "mem_free") else -1
        send("READY %d %d %d" % (journaled, base, low))
except (OSError, ValueError):
    if h:
        h.close()
    if journal_name == "hil_ja":
        h = None
        todo.extend(("make.py", "resume.py"))
    else:
        send("ERR r %d" % journaled)  # the link says: cannot resume at slot ...
