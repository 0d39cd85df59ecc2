# ruff: noqa: F821
# The algorithm's ask on the micro:bit board (embevo.core.online; an overlay of m.py, run
# in its globals at each slot boundary): `pending`, the genome of the next slot (the same
# until tell), and its `kind` (a letter: i initial, e reevaluation, c challenger);
# mutate.py makes a challenger.
if pending is None:
    if champion_fitness is None:
        kind = "i"
        pending = champion
    elif rnd() < p_reevaluate:
        kind = "e"
        pending = champion
    else:
        kind = "c"
        todo.insert(0, "mutate.py")  # the challenger
