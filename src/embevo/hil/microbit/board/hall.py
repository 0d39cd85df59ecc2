# ruff: noqa: F821
# The hall of fame on the micro:bit board (embevo.core.online; an overlay of m.py, run
# after tell.py and finish.py in its globals): the reign `ended` (why: r replaced, s
# restart, n end) is kept if it is among the best, with its genome (the challenger's list
# once replaced, the champion's otherwise). An entry is [score, evaluations, adopted_at,
# ended_by, genome]; the higher score first, then the earlier reign.
if ended is not None:
    u = ended
    j = len(hall)
    while j > 0 and not (
        hall[j - 1][0] > u[0] or (hall[j - 1][0] == u[0] and hall[j - 1][2] <= u[2])
    ):
        j -= 1
    if hall_of_fame_size is None or j < hall_of_fame_size:
        # the entry: the last one's lists when the hall is full, else new ones
        if len(hall) == hall_of_fame_size:
            v = hall.pop()
        elif entries:
            v = entries.pop()
        else:
            gc.collect()  # the new lists then go to the heap's lowest holes
            v = [0, 0, 0, 0, [0.0] * len(champion)]
        v[0] = u[0]
        v[1] = u[1]
        v[2] = u[2]
        v[3] = why
        u = challenger if why == "r" else champion
        for g in range(len(u)):
            v[4][g] = u[g]
        hall.insert(j, v)
    u = v = ended = None
