# ruff: noqa: F821
# The journal of the micro:bit board (resident, in the board's namespace: see base.py):
# a log of the fitness of every slot since the last snapshot of the algorithm's state.
# The snapshot is written at INIT (snapshot.py), which the link sends every 32 slots
# (link.SNAPSHOT_EVERY), so that the log stays short: a run has no length limit but the
# flash's wear. resume.py, restore.py and replay.py read them back.


def journal(f):
    # After every slot, before its END, the log, to one of two files in turn, by the
    # parity of the slot count (the micro:bit has no rename and no append: so the file it
    # did not write last is complete): the run's INIT fields (but the slot count and
    # step), `base` (4 bytes: the slot count B of the snapshot, times 2, plus 1 if it is
    # in the file hil_sb rather than hil_sa) and the fitness of every slot since B, 4 bytes
    # each (single precision; all little-endian).
    global journaled
    j = 4 * (journaled - (base >> 1))  # the bytes of the fitnesses in the last log
    journaled += 1
    u = open("hil_jb" if journaled & 1 else "hil_ja", "wb")
    u.write(head + struct.pack("<I", base))
    if j:
        h = open("hil_ja" if journaled & 1 else "hil_jb", "rb")
        h.read(len(head) + 4)
        while j > 0:  # (64 bytes at a time: a log is longer if the host takes no snapshot)
            u.write(h.read(min(j, 64)))
            j -= 64
        h.close()
    u.write(struct.pack("<f", f))
    u.close()
