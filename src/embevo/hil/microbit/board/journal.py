# ruff: noqa: F821
# The journal of the micro:bit board (resident, in the board's namespace: see base.py).


def journal(f):
    # After every slot, before its END, the board writes the run's
    # INIT fields (but the slot count and step) and the fitness of every slot so
    # far, 4 bytes each (single precision, little-endian), to one of two files in
    # turn: the micro:bit has no rename and no append, so the file it did not
    # write last is always complete. resume.py replays it.
    global journal_name, journaled
    g = "hil_ja" if journal_name == "hil_jb" else "hil_jb"
    u = open(g, "wb")
    u.write(head)
    if journaled:
        h = open(journal_name, "rb")
        h.read(len(head))
        j = 4 * journaled
        while j > 0:
            v = h.read(min(j, 64))
            if not v:
                break
            u.write(v)
            j -= len(v)
        h.close()
    u.write(struct.pack("<f", f))
    u.close()
    journal_name = g
    journaled += 1
