# ruff: noqa: UP031, F821
# INIT on the micro:bit board, after make.py (an overlay, run in the board's namespace: see
# base.py): to resume at slot S, restore.py takes the algorithm's state at the log's
# snapshot, at slot B (none for B = 0: the new algorithm of make.py), and replay.py
# replays the log's fitnesses of slots B to S - 1 through ask and tell (step.py), which
# gives the same state as the uninterrupted run because the algorithm is deterministic;
# then snapshot.py takes a snapshot at S. The log is the one written when the journal
# reached S slots (journal.py: the journal is at most a slot ahead of the host, and the log
# of slot S + 1 is the other file). This opens it (`opened`, False if it does not hold the
# run), checks its head and reads `base`.
opened = None
base = 0
try:
    if journaled:
        opened = open("hil_jb" if journaled & 1 else "hil_ja", "rb")
        if opened.read(len(head)) != head:
            raise ValueError
        base = struct.unpack("<I", opened.read(4))[0]
        if base >> 1 > journaled:
            raise ValueError
except (OSError, ValueError):
    if opened:
        opened.close()
    opened = False
if opened and base > 1:
    todo.append("restore.py")  # (and restore_genes.py, restore_hall.py)
todo.append("replay.py")
