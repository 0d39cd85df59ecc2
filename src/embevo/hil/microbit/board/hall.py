# The hall of fame on the micro:bit board (embevo.core.online; compiled when a reign ends,
# see step.py): entries [score, evaluations, adopted_at, ended_by, genome], best first.


def end(a, why):
    # end the reign and keep it in the hall if it is among the best: the higher score
    # first, then the earlier reign
    r = a.reign
    if r is None:
        return
    a.reign = None
    h = a.hall
    k = len(h)
    while k > 0 and not (h[k - 1][0] > r[0] or (h[k - 1][0] == r[0] and h[k - 1][2] <= r[2])):
        k -= 1
    if a.hall_of_fame_size is not None and len(h) == a.hall_of_fame_size:
        if k == len(h):
            return
        h.pop()
    h.insert(k, [r[0], r[1], r[2], why, list(a.champion)])
