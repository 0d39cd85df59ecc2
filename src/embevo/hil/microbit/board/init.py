# ruff: noqa: F821
# INIT on the micro:bit board (an overlay of m.py, run in its globals): the run's settings
# from the line's fields; make.py then makes the algorithm and resume.py resumes it.
# INIT mb1 <n_in> <n_out> <algorithm> <slots> <step> <seed> <hof> <rec> <eval> <restart_after>
import os

if len(fields) == 12 and fields[1] == b"mb1":
    n_in = int(fields[2])
    n_out = int(fields[3])
    readings = [0.0] * n_in
    journaled = int(fields[5])  # the slots the host has: the run resumes there
    base = int(fields[6])  # the step number of the run's next step
    seed = int(fields[7])
    hall_of_fame_size = None if fields[8] == b"-" else int(fields[8])
    recovery = int(fields[9])
    evaluation = int(fields[10])
    restart_after = None if fields[4] == b"online" else int(fields[11])
    head = b" ".join(fields[1:5] + fields[7:]) + b"\n"  # the journal's first line
    steps = 0
    slot_step = -1  # steps commanded in the current slot (-1: no slot yet)
    fitness = 0.0
    scoring = False
    if journaled == 0:  # a new run: no journal
        for g in ("hil_ja", "hil_jb"):
            try:
                os.remove(g)
            except OSError:
                pass
    journal_name = "hil_jb"  # the journal file to replay first is the other one
    h = None
    todo.extend(("make.py", "resume.py"))
    fields = line = None  # out of the overlays' way
else:
    send("ERR protocol version mismatch: this board speaks mb1")
