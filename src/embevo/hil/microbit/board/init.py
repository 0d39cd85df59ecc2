# ruff: noqa: F821
# INIT on the micro:bit board (an overlay, run after boot.py in the board's namespace: see
# base.py): the run's settings from the line's fields; seed.py then seeds the generator,
# lists.py makes the run's lists, make.py makes the algorithm, resume.py, restore.py and
# replay.py resume it (each a small overlay of its own: the smaller the source, the less
# heap its compile takes), and main says READY.
# INIT mb3 <n_in> <n_out> <o|r> <slots> <step> <seed in hex> <hof> <rec> <eval> <restart_after>
fields = fields.split(b" ")
if len(fields) == 12 and fields[1] == b"mb3":
    n_in = int(fields[2])
    journaled = int(fields[5])  # the slots the host has: the run resumes there
    expected = int(fields[6])  # the step number of the run's next step
    hall_of_fame_size = None if fields[8] == b"-" else int(fields[8])
    recovery = int(fields[9])
    evaluation = int(fields[10])
    restart_after = None if fields[4] == b"o" else int(fields[11])  # o online, r restart
    head = b" ".join(fields[1:5] + fields[7:]) + b"\n"  # the journal's first line
    slot_step = -1  # steps commanded in the current slot (-1: no slot yet)
    fitness = 0.0
    cache = None
    todo.extend(("seed.py", "lists.py", "make.py", "resume.py"))
else:
    send("ERR v")  # the link says: protocol version mismatch
fields = None
