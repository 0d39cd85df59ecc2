# ruff: noqa: F821
# The hall of fame on the micro:bit board (embevo.core.online; an overlay of m.py, run
# after tell.py and finish.py in its globals): the reign `ended` (why: r replaced, s
# restart, n end) is kept if it is among the best, with its genome (the challenger's list
# once replaced, the champion's otherwise). An entry is [score, evaluations, adopted_at,
# ended_by, genome]; the higher score first, then the earlier reign.
if ended is not None:
    r = ended
    j = len(hall)
    while j > 0 and not (
        hall[j - 1][0] > r[0] or (hall[j - 1][0] == r[0] and hall[j - 1][2] <= r[2])
    ):
        j -= 1
    if hall_of_fame_size is None or j < hall_of_fame_size:
        if len(hall) == hall_of_fame_size:
            hall.pop()
        hall.insert(j, [r[0], r[1], r[2], why, list(challenger if why == "r" else champion)])
    r = ended = None
