# ruff: noqa: UP031, F821
# FINISH on the micro:bit board (resident, in the board's namespace: see base.py).


def finish():
    # the champion's reign ends, then the hall of fame and the final champion (FINAL says
    # how many HOF lines came before it), each line printed a gene at a time (a line of
    # the hall holds 19 floats: it is never on the heap whole); asked again, the same
    # lines (keep ends a reign once); the journal stays until CLOSE: the host may refuse
    # the answer, or ask again
    keep("n")
    heap()
    for g in hall + [None]:
        x = None
        if g:
            put("HOF %s %d %d %s" % (hx(g[0]), g[1], g[2], g[3]))
            x = open("hil_h%d" % g[4], "rb")  # its genome (tell.py)
        else:
            put("FINAL %d %d %s %d" % (slots, len(hall), hx(champion_fitness), low))
        for j in range(len(champion)):
            put(" " + hx(struct.unpack("<d", x.read(8))[0] if x else champion[j]))
        if x:
            x.close()
        send("")
