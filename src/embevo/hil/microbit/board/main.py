# embevo's board program on a BBC micro:bit v1: main.py (the script in the hex) fills its
# own namespace, which is the board's: first every global name (names.py, made by
# firmware.py, so that its table is made once, at the bottom of the heap), then the
# resident modules, each compiled on its own (a small heap); then it runs the message loop
# until the board resets. A file is read at its size: one block on the heap.
import microbit  # (under CPython, the stand-in gives os.size)

for name in ("names.py", "m.py", "step.py", "loop.py"):
    import gc  # (again each time: names.py sets them to None)
    import os

    gc.collect()  # the compiler then starts in the heap's lowest hole
    exec(open(name).read(os.size(name)))
main()
