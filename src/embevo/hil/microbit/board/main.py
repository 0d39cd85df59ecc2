# embevo's board program on a BBC micro:bit v1: main.py (the script in the hex) fills its
# own namespace, which is the board's: first every global name (names.py, made by
# firmware.py, so that its table is made once, at the bottom of the heap), then the
# resident modules, each compiled on its own (a small heap: the largest first), and
# between them the overlays that answer a rare line that came before the board's reset
# (boot.py); then it runs the message loop until the board resets. A file is read at its
# size: one block on the heap. (The order is measured: on QEMU, each compile must find
# about 1.7 KB plus three times its source free.)
from microbit import uart  # (under CPython, the stand-in gives os.size)

for g in (
    "names.py",
    "messages.py",
    "step.py",
    "tell.py",
    "base.py",
    "ask.py",
    "boot.py",
    "loop.py",
    "journal.py",
):
    import gc  # (again each time: names.py sets them to None)
    import os

    gc.collect()  # the compiler then starts in the heap's lowest hole
    exec(open(g).read(os.size(g)))
    while todo:  # the overlays that init.py asks for
        g = todo.pop(0)
        gc.collect()
        exec(open(g).read(os.size(g)))
# The module's stack slots still point at the last file's text and code: a call with as
# many arguments writes them over, so that the collector can free those (about 250 bytes)
min(0, 0, 0, 0, 0, 0, 0, 0)
main()
