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
        fit = h.read(4)
        fit = struct.unpack("<f", fit)[0] if len(fit) == 4 else None
        if fit is None or fit != fit:  # short, or erased flash (NaN)
            raise ValueError
        todo.extend(("ask.py", "tell.py", "resume.py"))
    else:
        if h:
            h.close()
        h = None
        running = True
        send("READY %d %d %d" % (journaled, base, mem()))
except (OSError, ValueError):
    if h:
        h.close()
    if journal_name == "hil_ja":
        h = None
        todo.extend(("make.py", "resume.py"))
    else:
        send("ERR cannot resume at slot %d: no journal of this run holds it" % journaled)
