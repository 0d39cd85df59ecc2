# embevo's board program on a BBC micro:bit v1: main.py (the script in the hex) makes the
# board's namespace, `board`: first every global name (names.py, made by firmware.py, so
# that its table is made once at the bottom of the heap), then the resident modules, each
# compiled on its own (a small heap), then runs the message loop until the board resets.
board = {}
for name in ("names.py", "m.py", "step.py", "loop.py"):
    exec(open(name).read(), board)
board["main"]()
