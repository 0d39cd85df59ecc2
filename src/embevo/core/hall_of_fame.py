"""The hall of fame of SPEC section 3: every genome that reigned as champion, with its score.

An entry's score is the sum of every fitness its genome obtained while champion. The
reigning entry is kept apart (its score still grows); closed entries are kept best first
and, when the hall is bounded to K entries, only the best K survive, so that memory does
not grow with the number of slots on a microcontroller.
"""

ENDED_BY = ("replaced", "restart", "end")


class HallOfFameEntry:
    """One reign: `genome`, `score`, `evaluations`, `adopted_at` (slot), `ended_by` (None while it reigns).

    `genome` is an ``array('d')`` (a sequence of floats that costs a board 8 bytes a gene);
    treat it as read-only.
    """

    def __init__(self, genome, score, evaluations, adopted_at, ended_by=None):
        self.genome = genome
        self.score = score
        self.evaluations = evaluations
        self.adopted_at = adopted_at
        self.ended_by = ended_by


def _rank(entry):
    # Best score first; ties broken by the earlier reign, so that the order is total and
    # the same on every interpreter (MicroPython's sort is not stable).
    return (-entry.score, entry.adopted_at)


class HallOfFame:
    """Closed entries, best first, at most `size` of them (None: unbounded), and the reigning one."""

    def __init__(self, size=None):
        self.size = size
        self.closed = []
        self.reigning = None

    def crown(self, genome, fitness, slot):
        """A new champion got its first evaluation `fitness` in `slot`: open its entry."""
        self.reigning = HallOfFameEntry(genome, fitness, 1, slot)

    def close(self, reason):
        """End the reign (reason in ENDED_BY) and keep the entry if it is among the best."""
        entry = self.reigning
        if entry is None:
            return
        self.reigning = None
        entry.ended_by = reason
        self.closed.append(entry)
        self._trim(self.closed)

    def entries(self):
        """All kept entries, the reigning one included, best first (at most `size`)."""
        result = list(self.closed)
        if self.reigning is not None:
            result.append(self.reigning)
            self._trim(result)
        return result

    def _trim(self, entries):
        entries.sort(key=_rank)
        if self.size is not None and len(entries) > self.size:
            entries.pop()
