# ruff: noqa: F821
# FINISH on the micro:bit board (an overlay, run in the board's namespace: see m.py): the
# champion's reign ends (hall.py), then final.py sends the hall of fame and the final
# champion. The journal stays until CLOSE: the host may refuse the answer.
why = "n"
ended = reign
reign = None
readings = cache = pending = challenger = None  # the run is over: room for final.py
todo.extend(("hall.py", "final.py"))
