# ruff: noqa: UP031, F821
# FINISH on the micro:bit board (an overlay of m.py, run in its globals), in two runs: the
# champion's reign ends (hall.py), then the hall of fame and the final champion go out.
# The journal stays until CLOSE: the host may refuse the answer.
if why != "n":
    why = "n"
    ended = reign
    reign = None
    todo.extend(("hall.py", "finish.py"))
else:
    why = None
    for g in hall:
        send("HOF %s %d %d %s %s" % (hx(g[0]), g[1], g[2], g[3], " ".join([hx(x) for x in g[4]])))
    g = " ".join([hx(x) for x in champion])
    send("FINAL %d %s %d %s" % (slots, hx(champion_fitness), mem(), g))
    g = None
    running = False
