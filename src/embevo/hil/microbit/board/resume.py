# ruff: noqa: UP031, F821
# INIT on the micro:bit board, after make.py (an overlay, run in the board's namespace: see
# base.py): to resume at slot S, replay.py replays the first S fitnesses of the journal
# (step.py) through ask and tell, which gives the same state as the uninterrupted run
# because the algorithm is deterministic. Each of the two journal files is tried in turn,
# on a new algorithm; this opens the next one (`opened`) and checks its first line.
journal_name = "hil_ja" if journal_name == "hil_jb" else "hil_jb"
try:
    opened = None
    if journaled:
        opened = open(journal_name, "rb")
        if opened.read(len(head)) != head:
            raise ValueError
    todo.append("replay.py")
except (OSError, ValueError):
    if opened:
        opened.close()
    opened = None
    if journal_name == "hil_ja":
        todo.extend(("seed.py", "make.py", "resume.py"))
    else:
        send("ERR r %d" % journaled)  # the link says: cannot resume at slot ...
