"""A compiled twin of the core's (1+1)-online and (1+1)-restart-online, for a batch's runs.

Why: in a long run the pure-Python core (its `Rng` above all: some 40 random words a slot)
costs more than the simulator's slot. `CompiledAlgorithms` asks and tells every such run of
a batch at once, in numba, from array state, with the core's own random stream (the same
xoshiro128**, uniform floats and polar Gaussians) and the same decisions, so that every
genome, event, sigma, champion and hall-of-fame entry is the core's, bit for bit
(tests/experiment/test_compiled_core.py runs both side by side, slot by slot). Its state
comes from the core's `state_dict()` and goes back to one: a checkpoint is the core's
(the core's `from_state_dict` rebuilds it), so resumes and HIL never see the twin.

It covers exactly `OnePlusOneOnline` and `RestartOnline` (not subclasses) without a pending
island proposal; every other algorithm keeps the core's Python path (`covers`).
"""

from __future__ import annotations

import math
from itertools import repeat
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from embevo.core.checkpoint import _entry_dict as entry_dict  # the core state's own form
from embevo.core.online import HallOfFameEntry, OnePlusOneOnline, RestartOnline, insert_entry
from embevo.experiment.schema import decode_genome, encode_genome

# Columns of the integer state (one row per run).
_KIND = 0  # the pending slot's kind: 0 none, then _KINDS[code]
_HAS_FITNESS = 1  # has the champion a fitness (0: a fresh champion, not yet evaluated)
_REEVALUATIONS = 2
_SLOTS = 3
_RESTARTS = 4
_HAS_REIGN = 5
_REIGN_EVALUATIONS = 6
_REIGN_AT = 7  # the reign's adopted_at
_CHAMPION = 8  # which of the run's two genome rows is the champion (the other: challenger)
_HAS_SPARE = 9  # the generator's cached second Gaussian
_RESTART_AFTER = 10  # 0: never restarts
_RESTART_MIN = 11  # restart_sigma == "min"
_AVERAGE = 12  # reevaluation == "average"
_CLIP = 13  # bounds == "clip"
_RNG = 14  # the generator's four 32-bit words, columns 14..17
_N_INTS = 18
# Columns of the float state.
_FITNESS = 0
_SIGMA = 1
_REIGN_SCORE = 2
_SPARE = 3
_LOW = 4
_HIGH = 5
_SIGMA_INIT = 6
_SIGMA_MIN = 7
_SIGMA_MAX = 8
_P_REEVALUATE = 9
_N_FLOATS = 10

KINDS = (None, "initial", "reevaluation", "challenger")
EVENTS = ("initial", "adopted", "rejected", "reevaluated", "restart")
ENDED_BY = ("replaced", "restart")
_INITIAL, _REEVALUATION, _CHALLENGER = 1, 2, 3
_E_INITIAL, _E_ADOPTED, _E_REJECTED, _E_REEVALUATED, _E_RESTART = 0, 1, 2, 3, 4
# Columns of a slot's row: floats (fitness, champion fitness, sigma), ints (kind, event,
# has the champion a fitness, re-evaluations).
ROW_FLOATS, ROW_INTS = 3, 4
_M32 = 0xFFFFFFFF

_jit = njit(cache=True, error_model="numpy", nogil=True)


class Closed(NamedTuple):
    """A closed reign as the twin keeps it: a `schema.ClosedEntry` whose genome is already
    stored as the database stores it (`schema.encode_genome`: its float64 bytes), so that
    a chunk's end makes no list, entry object or packing per closed reign."""

    score: float
    evaluations: int
    adopted_at: int
    ended_by: str
    genome: bytes | str


@_jit
def _next_u32(ints: np.ndarray, b: int) -> int:
    # xoshiro128** in int64 arithmetic on 32-bit words (no product exceeds 2**41).
    s0, s1, s2, s3 = ints[b, _RNG], ints[b, _RNG + 1], ints[b, _RNG + 2], ints[b, _RNG + 3]
    x = (s1 * 5) & _M32
    result = ((((x << 7) | (x >> 25)) & _M32) * 9) & _M32
    t = (s1 << 9) & _M32
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = ((s3 << 11) | (s3 >> 21)) & _M32
    ints[b, _RNG], ints[b, _RNG + 1], ints[b, _RNG + 2], ints[b, _RNG + 3] = s0, s1, s2, s3
    return result


@_jit
def _random(ints: np.ndarray, b: int) -> float:
    high = _next_u32(ints, b) >> 6
    low = _next_u32(ints, b) >> 5
    return (high * 134217728.0 + low) / 9007199254740992.0


@_jit
def _gauss(ints: np.ndarray, floats: np.ndarray, b: int, sigma: float) -> float:
    # Rng.gauss(0.0, sigma), the polar method with its cached second deviate.
    if ints[b, _HAS_SPARE]:
        ints[b, _HAS_SPARE] = 0
        return 0.0 + sigma * floats[b, _SPARE]
    while True:
        u = 2.0 * _random(ints, b) - 1.0
        v = 2.0 * _random(ints, b) - 1.0
        s = u * u + v * v
        if 0.0 < s < 1.0:
            break
    factor = math.sqrt(-2.0 * math.log(s) / s)
    floats[b, _SPARE] = v * factor
    ints[b, _HAS_SPARE] = 1
    return 0.0 + sigma * (u * factor)


@_jit
def _reflect(x: float, low: float, high: float) -> float:
    # embevo.core.rng.reflect
    n = 0
    while x < low or x > high:
        if n == 1000:
            w = high - low
            t = (x - low) % (2.0 * w)
            x = low + (2.0 * w - t if t > w else t)
            return high if x > high else (x if x >= low else low)
        x = 2.0 * high - x if x > high else 2.0 * low - x
        n += 1
    return x


@_jit
def ask_all(ints: np.ndarray, floats: np.ndarray, genomes: np.ndarray, out: np.ndarray) -> None:
    """Every run's `ask()`: its pending genome into `out[b]` (drawn if none is pending)."""
    for b in range(ints.shape[0]):
        champion = ints[b, _CHAMPION]
        if ints[b, _KIND] == 0:
            if not ints[b, _HAS_FITNESS]:
                ints[b, _KIND] = _INITIAL
            elif _random(ints, b) < floats[b, _P_REEVALUATE]:
                ints[b, _KIND] = _REEVALUATION
            else:
                ints[b, _KIND] = _CHALLENGER
                sigma = floats[b, _SIGMA]
                low, high = floats[b, _LOW], floats[b, _HIGH]
                for k in range(genomes.shape[2]):
                    x = genomes[b, champion, k] + _gauss(ints, floats, b, sigma)
                    if not ints[b, _CLIP]:
                        if x < low or x > high:
                            x = _reflect(x, low, high)
                    else:
                        x = low if x < low else (high if x > high else x)
                    genomes[b, 1 - champion, k] = x
        row = champion if ints[b, _KIND] != _CHALLENGER else 1 - champion
        for k in range(genomes.shape[2]):
            out[b, k] = genomes[b, row, k]


@_jit
def _close(
    ints: np.ndarray,
    floats: np.ndarray,
    genomes: np.ndarray,
    b: int,
    ended_by: int,
    closed_f: np.ndarray,
    closed_i: np.ndarray,
    counter: np.ndarray,
) -> None:
    # The reigning entry closes (its genome is always the champion's row): kept in order.
    c = counter[0]
    counter[0] = c + 1
    closed_f[c, 0] = floats[b, _REIGN_SCORE]
    champion = ints[b, _CHAMPION]
    for k in range(genomes.shape[2]):
        closed_f[c, 1 + k] = genomes[b, champion, k]
    closed_i[c, 0] = b
    closed_i[c, 1] = ints[b, _REIGN_EVALUATIONS]
    closed_i[c, 2] = ints[b, _REIGN_AT]
    closed_i[c, 3] = ended_by
    ints[b, _HAS_REIGN] = 0


@_jit
def tell_all(
    fitness: np.ndarray,
    t: int,
    ask_next: bool,
    rows_f: np.ndarray,
    rows_i: np.ndarray,
    ints: np.ndarray,
    floats: np.ndarray,
    genomes: np.ndarray,
    closed_f: np.ndarray,
    closed_i: np.ndarray,
    counter: np.ndarray,
    out: np.ndarray,
) -> int:
    """Every run's `tell(fitness[b])`, its slot row into `rows_*[b, t]` and the reigns it
    closes into `closed_*` (from `counter[0]` on), then with `ask_next` every run's next
    `ask()` into `out` (one compiled call a slot). Returns -1; or, with nothing changed,
    the first run whose fitness is not finite, or -2 if `closed_*` may lack room."""
    if counter[0] + ints.shape[0] > closed_f.shape[0]:
        return -2
    for b in range(ints.shape[0]):
        if not math.isfinite(fitness[b]):
            return b
    for b in range(ints.shape[0]):
        f = fitness[b]
        kind = ints[b, _KIND]
        ints[b, _KIND] = 0
        slot = ints[b, _SLOTS]
        ints[b, _SLOTS] = slot + 1
        if kind == _REEVALUATION:
            ints[b, _REEVALUATIONS] += 1
            event = _E_REEVALUATED
            after = ints[b, _RESTART_AFTER]
            if after > 0 and ints[b, _REEVALUATIONS] >= after:
                event = _E_RESTART
            closed = False
            if ints[b, _HAS_REIGN]:
                floats[b, _REIGN_SCORE] += f
                ints[b, _REIGN_EVALUATIONS] += 1
                if event == _E_RESTART:
                    _close(ints, floats, genomes, b, 1, closed_f, closed_i, counter)
                    closed = True
            if closed:  # a fresh random champion (RestartOnline._restart)
                low, high = floats[b, _LOW], floats[b, _HIGH]
                champion = ints[b, _CHAMPION]
                for k in range(genomes.shape[2]):
                    genomes[b, champion, k] = low + (high - low) * _random(ints, b)
                ints[b, _HAS_FITNESS] = 0
                restart_min = ints[b, _RESTART_MIN]
                floats[b, _SIGMA] = floats[b, _SIGMA_MIN if restart_min else _SIGMA_INIT]
                ints[b, _REEVALUATIONS] = 0
                ints[b, _RESTARTS] += 1
            elif not ints[b, _AVERAGE]:
                floats[b, _FITNESS] = f
            else:
                floats[b, _FITNESS] = floats[b, _REIGN_SCORE] / ints[b, _REIGN_EVALUATIONS]
        else:
            event = _E_INITIAL
            if kind == _CHALLENGER:
                if not f > floats[b, _FITNESS]:
                    floats[b, _SIGMA] = min(2.0 * floats[b, _SIGMA], floats[b, _SIGMA_MAX])
                    event = _E_REJECTED
                else:
                    event = _E_ADOPTED
            if event != _E_REJECTED:
                if ints[b, _HAS_REIGN]:  # closed before the swap: the old champion's genome
                    _close(ints, floats, genomes, b, 0, closed_f, closed_i, counter)
                ints[b, _HAS_REIGN] = 1
                floats[b, _REIGN_SCORE] = f
                ints[b, _REIGN_EVALUATIONS] = 1
                ints[b, _REIGN_AT] = slot
                if event == _E_ADOPTED:
                    ints[b, _CHAMPION] = 1 - ints[b, _CHAMPION]
                    floats[b, _SIGMA] = floats[b, _SIGMA_MIN]
                    ints[b, _REEVALUATIONS] = 0
                floats[b, _FITNESS] = f
                ints[b, _HAS_FITNESS] = 1
        rows_f[b, t, 0] = f
        rows_f[b, t, 1] = floats[b, _FITNESS]
        rows_f[b, t, 2] = floats[b, _SIGMA]
        rows_i[b, t, 0] = kind
        rows_i[b, t, 1] = event
        rows_i[b, t, 2] = ints[b, _HAS_FITNESS]
        rows_i[b, t, 3] = ints[b, _REEVALUATIONS]
    if ask_next:
        ask_all(ints, floats, genomes, out)
    return -1


_loaded = False  # has this process called the compiled code yet?


def load_compiled() -> None:
    """Call the compiled code once on a dummy run, under the simulator's lock of the numba
    cache: workers started at once on a cold cache compile it once, not once each."""
    global _loaded
    if _loaded:
        return
    from embevo.sim.world import compile_lock

    ints, floats = np.zeros((1, _N_INTS), dtype=np.int64), np.ones((1, _N_FLOATS))
    ints[0, _RNG] = 1
    genomes, out = np.zeros((1, 2, 1)), np.zeros((1, 1))
    closed = (np.zeros((1, 2)), np.zeros((1, 4), dtype=np.int64), np.zeros(1, dtype=np.int64))
    rows = (np.zeros((1, 1, ROW_FLOATS)), np.zeros((1, 1, ROW_INTS), dtype=np.int64))
    with compile_lock(tell_all):
        ask_all(ints, floats, genomes, out)
        tell_all(np.zeros(1), 0, True, *rows, ints, floats, genomes, *closed, out)
    _loaded = True


def covers(algo: Any) -> bool:
    """Whether the twin can run `algo`: a core (1+1)-online or (1+1)-restart-online as
    such, with no island proposal or migrant pending."""
    if type(algo) not in (OnePlusOneOnline, RestartOnline):
        return False
    state = algo.state_dict()
    return state["proposal"] is None and state["pending_kind"] in KINDS


class CompiledAlgorithms:
    """The live state of several core algorithms (`covers`), asked and told all at once.

    `ask()` fills and returns the genomes ``(n, n_genes)``; `tell(fitness, ..., t, ask)` tells
    every run, writes its slot row at index ``t`` of `rows_f` / `rows_i` (see `new_rows`)
    and asks the next genomes;
    `state_dict(i)` is run `i`'s state in the core's format and `run(i)` the run as a chunk's
    end takes an algorithm (`TwinRun`)."""

    def __init__(self, algos: list[Any]) -> None:
        load_compiled()
        states = [a.state_dict() for a in algos]
        n_genes = len(states[0]["champion"])
        n = len(states)
        self.classes = [type(a) for a in algos]
        self.states = states  # the format, algorithm and params of each (fixed)
        self.sizes = [s["params"]["hall_of_fame_size"] for s in states]
        self.ints = np.zeros((n, _N_INTS), dtype=np.int64)
        self.floats = np.zeros((n, _N_FLOATS))
        self.genomes = np.zeros((n, 2, n_genes))
        self.out = np.zeros((n, n_genes))
        self.halls: list[list[Closed]] = []
        for b, state in enumerate(states):
            self._load(b, state)
        self.counter = np.zeros(1, dtype=np.int64)
        self._closed(64 * n)

    def _load(self, b: int, state: dict[str, Any]) -> None:
        ints, floats, p = self.ints[b], self.floats[b], state["params"]
        floats[[_LOW, _HIGH, _SIGMA_INIT, _SIGMA_MIN, _SIGMA_MAX, _P_REEVALUATE]] = [
            p["gene_min"], p["gene_max"], p["sigma_init"], p["sigma_min"], p["sigma_max"],
            p["p_reevaluate"],
        ]  # fmt: skip
        ints[_RESTART_AFTER] = p.get("restart_after") or 0
        ints[_RESTART_MIN] = p.get("restart_sigma") == "min"
        ints[_AVERAGE] = p["reevaluation"] == "average"
        ints[_CLIP] = p["bounds"] == "clip"
        rng = state["rng"]
        ints[_RNG : _RNG + 4] = rng[:4]
        ints[_HAS_SPARE] = rng[4] is not None
        floats[_SPARE] = 0.0 if rng[4] is None else rng[4]
        self.genomes[b, 0] = state["champion"]
        ints[_CHAMPION] = 0
        ints[_HAS_FITNESS] = state["champion_fitness"] is not None
        floats[_FITNESS] = state["champion_fitness"] or 0.0
        floats[_SIGMA] = state["sigma"]
        ints[_REEVALUATIONS] = state["reevaluations"]
        ints[_SLOTS] = state["slots"]
        ints[_RESTARTS] = state["restarts"]
        kind = state["pending_kind"]
        ints[_KIND] = KINDS.index(kind)
        if kind == "challenger":
            self.genomes[b, 1] = state["pending"]
        reign = state["reigning"]
        ints[_HAS_REIGN] = reign is not None
        if reign is not None:
            floats[_REIGN_SCORE] = reign["score"]
            ints[_REIGN_EVALUATIONS] = reign["evaluations"]
            ints[_REIGN_AT] = reign["adopted_at"]
        self.halls.append([_entry(e) for e in state["hall_of_fame"]])

    def _closed(self, capacity: int) -> None:
        """Room for `capacity` closed reigns (those closed so far go into the halls)."""
        self.drain()
        self.closed_f = np.zeros((capacity, 1 + self.genomes.shape[2]))
        self.closed_i = np.zeros((capacity, 4), dtype=np.int64)
        self._state = (self.ints, self.floats, self.genomes, self.closed_f, self.closed_i,
                       self.counter, self.out)  # fmt: skip

    def drain(self) -> None:
        """The reigns closed so far into each run's hall, in the order they closed."""
        count = int(self.counter[0])
        if not count:
            return
        width = 8 * self.genomes.shape[2]  # a genome's bytes: all of them in one copy
        genes = np.ascontiguousarray(self.closed_f[:count, 1:], dtype="<f8").tobytes()
        scores = self.closed_f[:count, 0].tolist()
        closed = zip(self.closed_i[:count].tolist(), scores, strict=True)
        for k, ((b, evaluations, adopted_at, ended_by), score) in enumerate(closed):
            genome = genes[k * width : (k + 1) * width]
            entry = Closed(score, evaluations, adopted_at, ENDED_BY[ended_by], genome)
            keep(self.halls[b], entry, self.sizes[b])
        self.counter[0] = 0

    def hall(self, b: int) -> list[Closed]:
        """Run `b`'s closed entries not yet taken, best first (the core's hall of fame)."""
        self.drain()
        if self.sizes[b] is None:
            self.halls[b].sort(key=_rank)
        return self.halls[b]

    def new_rows(self, slots: int) -> tuple[np.ndarray, np.ndarray]:
        """Empty slot rows for a chunk of `slots` slots."""
        n = len(self.states)
        return np.zeros((n, slots, ROW_FLOATS)), np.zeros((n, slots, ROW_INTS), dtype=np.int64)

    def ask(self) -> np.ndarray:
        """Every run's next genome, ``(n, n_genes)`` (the array `tell` refills)."""
        ask_all(self.ints, self.floats, self.genomes, self.out)
        return self.out

    def tell(
        self, fitness: np.ndarray, rows_f: np.ndarray, rows_i: np.ndarray, t: int, ask: bool
    ) -> np.ndarray:
        """Tell every run its slot's fitness (row `t` of `rows_*`); with `ask`, returns the
        genomes of the next slot (as `ask()`)."""
        bad = tell_all(fitness, t, ask, rows_f, rows_i, *self._state)
        if bad == -2:  # room for more closed reigns, and again
            self._closed(self.closed_f.shape[0])
            bad = tell_all(fitness, t, ask, rows_f, rows_i, *self._state)
        if bad >= 0:  # the core's own refusal
            raise ValueError(f"fitness must be a finite number, got {float(fitness[bad])!r}")
        return self.out

    def state_dict(self, b: int) -> dict[str, Any]:
        """Run `b`'s state, exactly as the core's `state_dict()` gives it."""
        ints, floats = self.ints[b].tolist(), self.floats[b].tolist()
        champion = self.genomes[b, ints[_CHAMPION]].tolist()
        kind = KINDS[ints[_KIND]]
        pending = None
        if kind is not None:
            row = ints[_CHAMPION] if kind != "challenger" else 1 - ints[_CHAMPION]
            pending = self.genomes[b, row].tolist()
        reign = None
        if ints[_HAS_REIGN]:
            reign = entry_dict(
                HallOfFameEntry(
                    champion, floats[_REIGN_SCORE], ints[_REIGN_EVALUATIONS], ints[_REIGN_AT], None
                )
            )
        return {
            **self.states[b],
            "rng": [*ints[_RNG : _RNG + 4], floats[_SPARE] if ints[_HAS_SPARE] else None],
            "champion": champion,
            "champion_fitness": floats[_FITNESS] if ints[_HAS_FITNESS] else None,
            "sigma": floats[_SIGMA],
            "reevaluations": ints[_REEVALUATIONS],
            "slots": ints[_SLOTS],
            "restarts": ints[_RESTARTS],
            "pending_kind": kind,
            "pending": pending,
            "proposal": None,
            "hall_of_fame": [entry_dict(_core_entry(e)) for e in self.hall(b)],
            "reigning": reign,
        }

    def run(self, b: int) -> TwinRun:
        """Run `b` as `chunks.finish_chunk` takes an algorithm."""
        return TwinRun(self, b)


class TwinRun:
    """One run of a `CompiledAlgorithms`, with the core algorithm's `finish()`,
    `take_closed()`, `state_dict()` and `hall_of_fame_size` (what a chunk's end needs)."""

    def __init__(self, twin: CompiledAlgorithms, b: int) -> None:
        self.twin = twin
        self.b = b
        self.hall_of_fame_size = twin.sizes[b]

    def take_closed(self) -> list[HallOfFameEntry]:
        """The entries closed since the last call, best first (the core's `take_closed`)."""
        return [_core_entry(e) for e in self.take_closed_rows()]

    def take_closed_rows(self) -> list[Closed]:
        """`take_closed()` as the database's rows (`chunks.take_closed` prefers it)."""
        twin = self.twin
        closed, twin.halls[self.b] = twin.hall(self.b), []
        return closed

    def finish(self) -> None:
        """End the run: its reigning entry closes with "end" (the core's `finish`)."""
        twin, b = self.twin, self.b
        twin.drain()
        if twin.ints[b, _HAS_REIGN]:
            champion = twin.genomes[b, twin.ints[b, _CHAMPION]].astype("<f8").tobytes()
            score, evaluations = (
                float(twin.floats[b, _REIGN_SCORE]),
                int(twin.ints[b, _REIGN_EVALUATIONS]),
            )
            entry = Closed(score, evaluations, int(twin.ints[b, _REIGN_AT]), "end", champion)
            keep(twin.halls[b], entry, self.hall_of_fame_size)
            twin.ints[b, _HAS_REIGN] = 0

    def state_dict(self) -> dict[str, Any]:
        return self.twin.state_dict(self.b)


def keep(hall: list[Closed], entry: Closed, size: int | None) -> None:
    """`entry` into a run's hall: as the core keeps it (`insert_entry`) when bounded; an
    unbounded hall keeps every entry, and is sorted when read (`CompiledAlgorithms.hall`:
    a stable sort by rank is the core's order of insertion)."""
    if size is None:
        hall.append(entry)
    else:
        insert_entry(hall, entry, size)


def _rank(entry: Closed) -> tuple[float, int]:
    return -entry.score, entry.adopted_at


def _entry(d: dict[str, Any]) -> Closed:
    """A checkpoint's hall-of-fame entry (`entry_dict`'s form) as the twin keeps it."""
    genome = encode_genome(d["genome"])
    return Closed(d["score"], d["evaluations"], d["adopted_at"], d["ended_by"], genome)


def _core_entry(entry: Closed) -> HallOfFameEntry:
    """A closed reign as the core's `HallOfFameEntry` (its genome a list of floats)."""
    genome = decode_genome(entry.genome)
    return HallOfFameEntry(genome, entry.score, entry.evaluations, entry.adopted_at, entry.ended_by)


def slot_rows(run_id: int, start: int, rows_f: np.ndarray, rows_i: np.ndarray) -> list[tuple]:
    """A run's slot rows (`chunks.slot_row`'s tuples) from the twin's rows, slot `start` on."""
    n = rows_f.shape[0]
    fitness, champion, sigma = rows_f.T.tolist()
    kinds, events, has, reevaluations = rows_i.T.tolist()
    champion = [f if h else None for f, h in zip(champion, has, strict=True)]
    columns = (
        repeat(run_id, n), range(start, start + n), map(KINDS.__getitem__, kinds), fitness,
        map(EVENTS.__getitem__, events), champion, sigma, reevaluations,
    )  # fmt: skip
    return list(zip(*columns, strict=True))


if __name__ == "__main__":  # `make venv`: compile into numba's cache now, not at a first run
    import time

    start = time.process_time()
    load_compiled()
    print(
        f"embevo: the algorithms' compiled twin is ready ({time.process_time() - start:.1f} s CPU)"
    )
