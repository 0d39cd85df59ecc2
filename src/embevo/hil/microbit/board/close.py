# ruff: noqa: F821
# CLOSE on the micro:bit board (an overlay of m.py, run in its globals): the host has kept
# the run, so there is nothing to resume any more.
import os

for g in ("hil_ja", "hil_jb"):
    try:
        os.remove(g)
    except OSError:
        pass
running = False
send("CLOSED")
