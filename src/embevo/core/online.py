"""(1+1)-online and (1+1)-restart-online (docs/algorithms.md, sections 2 and 3), slot by slot.

`ask()` gives the genome to run in the next slot; `tell(fitness)` takes what that slot
scored and returns what happened: "initial" (a fresh champion's first evaluation),
"adopted" (the challenger was strictly better), "rejected", "reevaluated" (the champion
was re-evaluated and kept) or "restart". Also here: the hall of fame and the argument
checks that the other core modules share.
"""

# Every random number comes from the algorithm's own `Rng`, so a seed gives the same run on
# CPython and MicroPython; `state_dict()` / `from_state_dict()` (in `checkpoint`, loaded
# only when used, to spare a board's heap) let a run stop after any slot and go on exactly.
#
# The hall of fame lives here (a module of its own would cost a board its own module
# overhead); its entry and `next_reign`, the reign that makes one (shared with External and
# the analysis), are in `rng` for a board's heap (see there): every genome that reigned as champion, with its score, the sum of every
# fitness it obtained while champion, kept best first; when the hall is bounded to K
# entries only the best K stay, so that memory does not grow with the number of slots.
#
# Heap on a board. A MicroPython board keeps this module's code resident while it runs, and
# every function, property, name and long string literal costs heap there; so do the
# docstrings while a `.py` source is compiled on the board (hence these comments). Hence
# the shared `check_*` helpers and their one set of error messages, and string literals
# ("initial", "reevaluation", "challenger": what the pending slot evaluates, exposed as
# `candidate_kind`) rather than module constants, whose names would be resident too. And a
# run makes no genome array that outlives its slot: big objects made in the middle of a run
# and kept would fragment a board's heap, which MicroPython never compacts. The champion
# and the challenger are two arrays made once (an adopted challenger swaps places with the
# old champion), and a bounded hall of fame makes its K + 1 genome arrays at the start and
# reuses those of the entries it drops.

from array import array

from embevo.core.rng import HallOfFameEntry, Rng, next_reign, reflect


def check_number(name, value, low=None, high=None):
    """`value` as a float, or a ValueError naming `name` and the range expected."""
    # `value - value` is NaN for NaN and for +-inf: a finiteness test that needs no `math`.
    if not isinstance(value, (int, float)) or isinstance(value, bool) or value - value != 0.0:
        raise ValueError("%s must be a finite number, got %r" % (name, value))
    if (low is not None and value < low) or (high is not None and value > high):
        raise ValueError("%s must be in [%r, %r], got %r" % (name, low, high, value))
    return float(value)


def check_int(name, value, low):
    """`value` if it is an int >= `low`, else a ValueError naming `name`."""
    if not isinstance(value, int) or isinstance(value, bool) or value < low:
        raise ValueError("%s must be an int >= %d, got %r" % (name, low, value))
    return value


def check_choice(name, value, choices):
    """`value` if it is one of `choices`, else a ValueError naming `name`."""
    if value not in choices:
        raise ValueError("%s must be one of %r, got %r" % (name, choices, value))
    return value


def as_list(genome):
    """`genome` as a new list."""
    # Made at its final size: `list()` would grow it step by step, which leaves holes in a
    # board's heap.
    copy = [0.0] * len(genome)
    for k in range(len(genome)):
        copy[k] = genome[k]
    return copy


def insert_entry(entries, entry, size):
    """Put `entry` into `entries`, best first, keeping the best `size` (None: all); returns
    the entry that dropped out (maybe `entry` itself), or None."""
    # Best first is the higher score, then the earlier reign; an entry equal to one already
    # there goes after it. That order is total, so it is the same on every interpreter
    # (MicroPython's sort is not stable), and inserting in place needs no sort key objects.
    position = len(entries)
    while position > 0:
        other = entries[position - 1]
        if other.score > entry.score or (
            other.score == entry.score and other.adopted_at <= entry.adopted_at
        ):
            break
        position -= 1
    if size is not None and len(entries) == size:  # full: the worst of the size + 1 drops
        if position == size:
            return entry
        dropped = entries.pop()  # first, so that the list never grows past `size` items
        entries.insert(position, entry)
        return dropped
    entries.insert(position, entry)
    return None


class OnePlusOneOnline:
    """(1+1)-online: a champion, a challenger per slot, re-evaluations against noise."""

    # Parameters (docs/algorithms.md; all keywords; comments rather than a docstring, which a
    # board compiling this source would hold on its heap):
    #   n_genes: genome length (18 = 8 sensors + bias -> 2 outputs).
    #   seed: int >= 0 seeding the algorithm's own generator.
    #   gene_min, gene_max: the gene range; the first champion is uniform in it.
    #   sigma_init, sigma_min, sigma_max: mutation step size at start, after an adoption,
    #     and its bound when it doubles after a rejection.
    #   p_reevaluate: probability that a slot re-evaluates the champion.
    #   reevaluation: "overwrite" (the new fitness replaces the champion's) or "average"
    #     (the champion's fitness is the mean of all its evaluations as champion).
    #   bounds: "bounce" (reflect an out-of-range gene back into the range) or "clip".
    #   hall_of_fame_size: None (keep every entry) or K (keep the best K by score).

    algorithm_name = "online"
    param_names = (
        "n_genes",
        "seed",
        "gene_min",
        "gene_max",
        "sigma_init",
        "sigma_min",
        "sigma_max",
        "p_reevaluate",
        "reevaluation",
        "bounds",
        "hall_of_fame_size",
    )
    restart_after = None  # plain (1+1)-online never restarts; RestartOnline sets a count
    _proposal = None  # a genome offered by another robot: see `island.propose`

    def __init__(
        self,
        *,
        n_genes=18,
        seed=0,
        gene_min=-4.0,
        gene_max=4.0,
        sigma_init=1.0,
        sigma_min=0.01,
        sigma_max=4.0,
        p_reevaluate=0.2,
        reevaluation="overwrite",
        bounds="bounce",
        hall_of_fame_size=None,
    ):
        self.n_genes = check_int("n_genes", n_genes, 1)
        self.seed = check_int("seed", seed, 0)
        self.gene_min = check_number("gene_min", gene_min)
        self.gene_max = check_number("gene_max", gene_max)
        if not self.gene_max > self.gene_min:
            raise ValueError("gene_max must be > gene_min, got %r <= %r" % (gene_max, gene_min))
        self.sigma_min = check_number("sigma_min", sigma_min, 1e-300)
        self.sigma_max = check_number("sigma_max", sigma_max, self.sigma_min)
        self.sigma_init = check_number("sigma_init", sigma_init, self.sigma_min, self.sigma_max)
        self.p_reevaluate = check_number("p_reevaluate", p_reevaluate, 0.0, 1.0)
        self.reevaluation = check_choice("reevaluation", reevaluation, ("overwrite", "average"))
        self.bounds = check_choice("bounds", bounds, ("bounce", "clip"))
        if hall_of_fame_size is not None:
            check_int("hall_of_fame_size", hall_of_fame_size, 1)
        self.hall_of_fame_size = hall_of_fame_size

        self._rng = Rng(self.seed)
        self._champion = array("d", range(n_genes))  # the two genomes, made once
        self._challenger = array("d", range(n_genes))
        self._new_champion()
        self._sigma = self.sigma_init
        self._reevaluations = 0
        self._slots = 0
        self._restarts = 0
        self._pending_kind = None
        self._pending = None
        self._reign = None  # the reigning entry (None before a first evaluation, after finish())
        self._hall = []  # the closed entries, best first
        self._rows = []  # free genome arrays for the entries to come
        for _ in range(0 if hall_of_fame_size is None else hall_of_fame_size + 1):
            self._rows.append(array("d", range(n_genes)))
        self._lent = False  # has `hall_of_fame` handed out the kept genomes?

    def get_params(self):
        """Every constructor keyword with its value: ``type(a)(**a.get_params())`` rebuilds `a` fresh."""
        params = {}
        for name in self.param_names:
            params[name] = getattr(self, name)
        return params

    # -- read-only state ---------------------------------------------------------

    @property
    def champion(self):
        return as_list(self._champion)

    @property
    def champion_fitness(self):
        """The champion's fitness; None before a fresh champion's first evaluation."""
        return self._champion_fitness

    @property
    def sigma(self):
        return self._sigma

    @property
    def reevaluations(self):
        """Re-evaluations of the current champion since it was adopted."""
        return self._reevaluations

    @property
    def slots(self):
        """Slots told so far."""
        return self._slots

    @property
    def restarts(self):
        return self._restarts

    @property
    def hall_of_fame(self):
        """The entries (reigning one included, with ended_by None), best score first."""
        # No entry or genome handed out changes afterwards.
        self._lent = True  # so the genomes of dropped entries are not reused from now on
        entries = list(self._hall)
        reign = self._reign
        if reign is not None:
            reign = HallOfFameEntry(
                self._champion[:], reign.score, reign.evaluations, reign.adopted_at, None
            )
            insert_entry(entries, reign, self.hall_of_fame_size)
        return entries

    @property
    def candidate_kind(self):
        """What the pending slot evaluates: "initial", "reevaluation", "challenger", or None."""
        return self._pending_kind

    # -- the loop ------------------------------------------------------------------

    def ask(self):
        """The genome to run in the next slot (the same one until `tell`)."""
        if self._pending is None:
            if self._champion_fitness is None:
                self._pending_kind = "initial"  # a fresh champion's first evaluation
                self._pending = self._champion
            elif self._rng.random() < self.p_reevaluate:
                self._pending_kind = "reevaluation"  # the champion, again
                self._pending = self._champion
            elif self._proposal is not None:
                from embevo.core.island import take_proposal

                self._pending_kind = "migrant"  # a genome another robot offered (island model)
                self._pending = take_proposal(self, self._challenger)
            else:
                self._pending_kind = "challenger"  # a mutated copy of the champion
                self._pending = self._mutate()
        return as_list(self._pending)

    def tell(self, fitness):
        """Report the pending slot's fitness; returns the event (see the module docstring)."""
        if self._pending is None:
            raise RuntimeError("tell() called without a pending ask()")
        fitness = check_number("fitness", fitness)
        kind = self._pending_kind
        candidate = self._pending
        self._pending = None
        self._pending_kind = None
        slot = self._slots
        self._slots += 1

        if kind == "reevaluation":
            self._reevaluations += 1
            event = "reevaluated"
            if self.restart_after is not None and self._reevaluations >= self.restart_after:
                event = "restart"
            self._reign, closed = next_reign(self._reign, event, None, fitness, slot)
            if closed is not None:
                self._keep(closed)
                self._restart()
            elif self.reevaluation == "overwrite":
                self._champion_fitness = fitness
            else:
                self._champion_fitness = self._reign.score / self._reign.evaluations
            return event
        event = "initial"  # a fresh champion's first evaluation
        if kind == "challenger" or kind == "migrant":
            # A migrant says nothing about this robot's mutation step: sigma stays.
            if not fitness > self._champion_fitness:
                if kind == "challenger":
                    self._sigma = min(2.0 * self._sigma, self.sigma_max)
                return "rejected"
            event = "adopted"
        self._reign, closed = next_reign(self._reign, event, candidate, fitness, slot)
        if closed is not None:
            self._keep(closed)  # (it copies the old champion's genome before the swap)
        if event == "adopted":
            self._champion, self._challenger = candidate, self._champion
            if kind == "challenger":
                self._sigma = self.sigma_min
            self._reevaluations = 0
        self._champion_fitness = fitness
        return event

    def finish(self):
        """End the run: close the reigning hall-of-fame entry with "end"."""
        self._reign, closed = next_reign(self._reign, "end", None, 0.0, self._slots)
        if closed is not None:
            self._keep(closed)

    def take_closed(self):
        # Hand over the closed entries (best first) and forget them: the algorithm never
        # reads them again, so the run goes on the same; the caller keeps them.
        closed = self._hall
        self._hall = []
        return closed

    # -- the hall of fame ------------------------------------------------------------

    def _keep(self, entry):
        # Keep a copy of the closed `entry` in the hall if it is among the best.
        genome = self._rows.pop() if self._rows else array("d", range(self.n_genes))
        for k in range(len(genome)):
            genome[k] = entry.genome[k]
        entry = HallOfFameEntry(
            genome, entry.score, entry.evaluations, entry.adopted_at, entry.ended_by
        )
        dropped = insert_entry(self._hall, entry, self.hall_of_fame_size)
        if dropped is entry or (dropped is not None and not self._lent):
            self._rows.append(dropped.genome)  # its genome array serves again

    # -- variation -----------------------------------------------------------------

    def _new_champion(self):
        # A uniformly random champion, written over the old one (its reign is closed).
        rng = self._rng
        genome = self._champion
        for k in range(len(genome)):
            genome[k] = rng.uniform(self.gene_min, self.gene_max)
        self._champion_fitness = None

    def _mutate(self):
        # The challenger: the champion plus N(0, sigma) on every gene, kept in bounds.
        rng = self._rng
        sigma = self._sigma
        low = self.gene_min
        high = self.gene_max
        bounce = self.bounds == "bounce"
        champion = self._champion
        child = self._challenger
        for k in range(len(child)):
            x = champion[k] + rng.gauss(0.0, sigma)
            if bounce:
                if x < low or x > high:
                    x = reflect(x, low, high)
            else:
                x = low if x < low else (high if x > high else x)
            child[k] = x
        return child

    # -- checkpoints -----------------------------------------------------------------

    def state_dict(self):
        """The whole state as JSON-serialisable plain data (format version included)."""
        from embevo.core.checkpoint import state_dict

        return state_dict(self)

    @classmethod
    def from_state_dict(cls, state):
        """Rebuild from `state_dict()`: the rebuilt run goes on exactly as the original would."""
        from embevo.core.checkpoint import from_state_dict

        return from_state_dict(cls, state)


class RestartOnline(OnePlusOneOnline):
    """(1+1)-restart-online: (1+1)-online that restarts from a random genome when stalled."""

    # When the champion has been re-evaluated `restart_after` times without being replaced,
    # its reign ends ("restart") and a new uniformly random genome becomes the champion, to
    # be evaluated in the next slot. `restart_sigma` is the step size after a restart:
    # "init" (sigma_init, the default) or "min" (sigma_min). Other parameters as
    # OnePlusOneOnline.

    algorithm_name = "restart"
    param_names = OnePlusOneOnline.param_names + ("restart_after", "restart_sigma")

    # The shared parameters pass through to OnePlusOneOnline (a second copy of its
    # signature would cost a board's heap); `get_params()` lists them all.
    def __init__(self, *, restart_after=7, restart_sigma="init", **params):
        self.restart_after = check_int("restart_after", restart_after, 1)
        self.restart_sigma = check_choice("restart_sigma", restart_sigma, ("init", "min"))
        OnePlusOneOnline.__init__(self, **params)

    def _restart(self):
        # The reign just closed by "restart" (see `next_reign`): a random champion follows.
        self._new_champion()
        self._sigma = self.sigma_init if self.restart_sigma == "init" else self.sigma_min
        self._reevaluations = 0
        self._restarts += 1
