"""Which validated entries a claim compares: the selection rules, and their statistics on
resampled runs.

The paper validates the best 628 entries of each hall of fame (`paper`). The other rules
ask whether the verdict depends on that choice: `fraction` (the same share of each hall,
`fraction:F`, default 30%), `all` (every entry), `final` (each run's final champion, the
controller a robot is left with) and `best-per-run` (each run's best-scored entry).

A seed's data is, per algorithm, its runs: each run's hall-of-fame scores best first and
the validation fitness of the entries validated (None for the others). A resample of the
runs is a count per run (how many times it was drawn); the hall of fame of the resampled
runs holds each entry that many times. Every statistic below takes a block of such counts
at once (one row per resample) and redoes the whole selection on it, so a resample only
re-selects among the stored validation values.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from embevo.experiment.selection_rules import (  # noqa: F401 (the rules, re-exported)
    DEFAULT_FRACTION,
    DEFAULT_SELECTION,
    RULE_TEXT,
    RULES,
    needs,
    parse_selection,
    rule_fraction,
    rule_name,
)


@dataclass(frozen=True)
class Runs:
    """One algorithm's runs in one seed, as the rules need them (see the module's doc)."""

    run_of: np.ndarray  # (E,) the run (0..R-1) of each entry, entries in the store's order
    value: np.ndarray  # (E,) validation fitness, NaN where not validated
    final: np.ndarray  # (R,) validation fitness of each run's final champion (NaN: none)
    best: np.ndarray  # (R,) validation fitness of each run's best-scored entry (NaN: none)
    n_runs: int

    @classmethod
    def from_summary(cls, runs: Sequence[dict[str, Any]]) -> Runs:
        """From `summary.json`'s per-run lists (`scores`, `values`, `final`)."""
        scores, run_of, values = [], [], []
        final = np.full(len(runs), np.nan)
        best = np.full(len(runs), np.nan)
        for r, run in enumerate(runs):
            vals = [np.nan if v is None else float(v) for v in run["values"]]
            scores += run["scores"]
            values += vals
            run_of += [r] * len(vals)
            if run.get("final") is not None:
                final[r] = vals[run["final"]]
            if vals:
                best[r] = vals[0]
        # The store's order: score best first, then the run, then the reign (kept by a stable sort).
        order = np.argsort(-np.asarray(scores, dtype=float), kind="stable")
        return cls(
            run_of=np.asarray(run_of, dtype=np.intp)[order],
            value=np.asarray(values, dtype=float)[order],
            final=final,
            best=best,
            n_runs=len(runs),
        )

    @classmethod
    def of_values(cls, values: Sequence[float]) -> Runs:
        """Values with no run structure: each its own unit (a run of one entry)."""
        v = np.asarray(values, dtype=float)
        return cls(run_of=np.arange(len(v)), value=v, final=v.copy(), best=v.copy(), n_runs=len(v))

    @cached_property
    def by_value(self) -> np.ndarray:
        """The validated entries (their indices), lowest value first (ties: store order)."""
        keep = np.flatnonzero(np.isfinite(self.value))
        return keep[np.argsort(self.value[keep], kind="stable")]

    @cached_property
    def so_far(self) -> np.ndarray:
        """`_entries_among_first` of the entries in the store's order (made once: every
        block of resamples of the cutoff rules searches it)."""
        return _entries_among_first(self.run_of, self.n_runs)


def selected(runs: Runs, rule: str, counts: np.ndarray, top: int) -> tuple[np.ndarray, np.ndarray]:
    """(values in value order, weights (B, M) int32): the validated entries the rule
    selects in each resample (`counts` (B, R): how often each run was drawn)."""
    weighed = select(runs, rule, counts, top)
    return weighed.values, weighed.weights[:, 1:]


def select(runs: Runs, rule: str, counts: np.ndarray, top: int) -> Weighed:
    """`selected`, as a `Weighed` (its medians and A12 then cost one pass over the weights)."""
    name = rule_name(rule)
    # counts with a column of zeros last: the weights' column 0 (see `Weighed`) gathers it
    zero = np.zeros((len(counts), runs.n_runs + 1), dtype=np.int32)
    zero[:, :-1] = counts
    if name in ("final", "best-per-run"):
        per_run = runs.final if name == "final" else runs.best
        keep = np.flatnonzero(np.isfinite(per_run))
        keep = keep[np.argsort(per_run[keep], kind="stable")]
        return Weighed(per_run[keep], zero[:, np.concatenate(([runs.n_runs], keep))])
    keep = runs.by_value
    if name == "all":
        return Weighed(
            runs.value[keep], zero[:, np.concatenate(([runs.n_runs], runs.run_of[keep]))]
        )
    counts = zero[:, :-1]
    cutoff = rule_cutoff(runs, rule, counts, top)
    # Walking the entries best score first, a row keeps each entry's whole weight (its
    # run's count) until the entry where its weight so far reaches the cutoff (`stop`),
    # which keeps what the cutoff leaves; the entries after it weigh 0. Only the entries
    # some row keeps a weight of (up to the furthest stop) are weighed: an entry of no
    # weight changes no median nor A12.
    stop, left = _stops(runs, counts, cutoff)
    reach = min(int(stop.max()) + 1, len(runs.run_of)) if len(stop) else 0
    keep = keep[keep < reach]
    weights = zero[:, np.concatenate(([runs.n_runs], runs.run_of[keep]))]
    weights[:, 1:] *= keep[None, :] <= stop[:, None]
    column = np.full(len(runs.run_of) + 1, -1)  # each weighed entry's column (-1: none)
    column[keep] = np.arange(1, len(keep) + 1)
    rows = np.flatnonzero(column[stop] >= 0)
    weights[rows, column[stop[rows]]] = left[rows]
    return Weighed(runs.value[keep], weights)


def rule_cutoff(runs: Runs, rule: str, counts: np.ndarray, top: int) -> np.ndarray:
    """(B,) how many entries (each its run's count) a cutoff rule keeps in each resample."""
    total = counts @ np.bincount(runs.run_of, minlength=runs.n_runs).astype(np.int64)
    if rule_name(rule) == "paper":
        return np.minimum(total, top) if top else total
    return np.maximum(np.ceil(rule_fraction(rule) * total - 1e-9), 1).astype(np.int64)


class Weighed:
    """Values (sorted) and their weights in each resample, as `weighted_median` and
    `weighted_a12` take them, with the running sum they both search: `weights` (B, 1 + M)
    has a column of zeros first, and `running` is its cumulative sum over the rows laid
    end to end, so `running[b, 0]` is the weight of the rows before row b and
    `running[b, k]` that plus the row's first k weights (int32 where the block's sum fits). One binary search over the
    whole block then finds every row's medians (a row's running sums lie between the
    rows before and after it), and the integer sums are those of each row's own
    cumulative sum shifted by `running[b, 0]`: the same numbers, exactly."""

    def __init__(self, values: np.ndarray, weights: np.ndarray) -> None:
        self.values = values
        self.weights = weights
        # int32 where the block's sum fits (a cast to int64 on the way costs 20 times more)
        fits = not weights.size or int(weights.max()) * weights.size < 2**30  # twice fits too
        running = np.cumsum(weights, axis=None, dtype=np.int32 if fits else np.int64)
        self.running = running.reshape(weights.shape)

    def total(self) -> np.ndarray:
        """(B,) each row's total weight."""
        return self.running[:, -1] - self.running[:, 0]

    def median(self) -> np.ndarray:
        """Per row, the median of the values each repeated its weight's times: exactly
        `np.median` of that sample (NaN for an empty one)."""
        rows, width = self.running.shape
        out = np.full(rows, np.nan)
        m = len(self.values)
        if not m:
            return out
        n = self.total()
        ok = n > 0
        if not ok.any():
            return out
        # a row's first k values with running weight <= t: its position in the block's
        # running sums (the rows before, this row's column 0, its k) less width b + 1
        flat, before = self.running.ravel(), self.running[:, 0]
        shift = np.arange(rows) * width + 1
        lo = np.searchsorted(flat, before + (n - 1) // 2, side="right") - shift
        hi = np.searchsorted(flat, before + n // 2, side="right") - shift
        lo, hi = np.minimum(lo[ok], m - 1), np.minimum(hi[ok], m - 1)
        out[ok] = (self.values[lo] + self.values[hi]) / 2
        return out

    def a12(self, chal: Weighed) -> np.ndarray:
        """Per row, Vargha-Delaney A12 of `chal` against these values: the chance that a
        challenger value beats a baseline one, ties counting half (NaN if either is empty)."""
        out = np.full(len(self.weights), np.nan)
        if not self.values.size or not chal.values.size:
            return out
        nb, nc = self.total(), chal.total()
        ok = (nb > 0) & (nc > 0)
        if not ok.any():
            return out
        # twice the baseline weight below each challenger value plus the weight tied with
        # it; column 0 of the challenger (weight 0) takes any column
        left = np.searchsorted(self.values, chal.values, side="left")
        right = np.searchsorted(self.values, chal.values, side="right")
        left, right = np.concatenate(([0], left)), np.concatenate(([0], right))
        ties = self.running[:, left] + self.running[:, right]
        twice = np.einsum("ij,ij->i", chal.weights, ties, dtype=np.float64)  # exact integers
        wins = (twice - 2 * self.running[:, 0].astype(np.int64) * nc) / 2
        out[ok] = (wins / (nb.astype(float) * nc.astype(float)))[ok]
        return out


def _stops(runs: Runs, counts: np.ndarray, cutoff: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row, (the first of the best-scored entries whose weight so far (each its run's
    count) reaches the row's cutoff, the number of entries if none does; the weight that
    entry keeps: the cutoff less the weight of the entries before it)."""
    entries = len(runs.run_of)
    if not entries:
        return np.zeros(len(counts), dtype=np.intp), np.zeros(len(counts), dtype=np.int64)
    so_far = runs.so_far
    never = counts @ so_far[:, -1] < cutoff
    stop = np.where(never, entries, _first_exceeding(counts, so_far, cutoff - 1))
    left = cutoff - np.einsum("br,rb->b", counts, so_far[:, stop])
    return stop, left


def _entries_among_first(run_of: np.ndarray, n_runs: int) -> np.ndarray:
    """(runs, entries + 1): [r, j], how many of the first j entries (in `run_of`'s order)
    are of run r."""
    table = np.zeros((n_runs, len(run_of) + 1), dtype=np.int64)
    table[run_of, np.arange(1, len(run_of) + 1)] = 1
    return np.cumsum(table, axis=1)


def _first_exceeding(counts: np.ndarray, table: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """Per row of `counts` (B, runs), the first entry j whose weight up to and with it,
    `counts @ table[:, j + 1]` (`table` of `_entries_among_first`), exceeds the row's
    `limit` (the last entry if none does): a search of all rows at once."""
    lo = np.zeros(len(counts), dtype=np.intp)
    hi = np.full(len(counts), table.shape[1] - 2)
    while (lo < hi).any():
        mid = (lo + hi) // 2
        above = np.einsum("br,rb->b", counts, table[:, mid + 1]) > limit
        hi = np.where(above, mid, hi)
        lo = np.where(above | (lo == hi), lo, mid + 1)
    return lo


def _padded(weights: np.ndarray) -> np.ndarray:
    out = np.zeros((len(weights), weights.shape[1] + 1), dtype=np.int32)
    out[:, 1:] = weights
    return out


def weighted_median(values: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Per row, the median of `values` (sorted) each repeated its weight's times: exactly
    `np.median` of that sample (NaN for an empty one)."""
    return Weighed(values, _padded(weights)).median()


def weighted_a12(
    base: tuple[np.ndarray, np.ndarray], chal: tuple[np.ndarray, np.ndarray]
) -> np.ndarray:
    """Per row, Vargha-Delaney A12 of the challenger against the baseline (`Weighed.a12`)."""
    return Weighed(base[0], _padded(base[1])).a12(Weighed(chal[0], _padded(chal[1])))


class AllRule:
    """The `all` rule's statistics in run space: every validated entry weighs its run's
    count, so a resample's cumulative weight at any value is its counts times a table of
    how many entries of each run lie below that value; the medians are found by searching
    that table and A12 is counts x (runs x runs table) x counts. The same numbers as
    `weighted_median` and `weighted_a12` of `selected(runs, "all", ...)`, exactly (integer
    sums; the same final divisions), at a cost in runs, not entries, per resample."""

    def __init__(self, runs: Runs) -> None:
        keep = np.flatnonzero(np.isfinite(runs.value))
        keep = keep[np.argsort(runs.value[keep], kind="stable")]
        self.values = runs.value[keep]
        self.run_of = runs.run_of[keep]
        # below[r, m]: the entries of run r among the m lowest values
        self.below = _entries_among_first(self.run_of, runs.n_runs)

    def weight(self, counts: np.ndarray) -> np.ndarray:
        """(B,) each resample's total weight."""
        return counts @ self.below[:, -1]

    def median(self, counts: np.ndarray) -> np.ndarray:
        """`weighted_median` of the resamples `counts` (B, R)."""
        out = np.full(len(counts), np.nan)
        m = len(self.values)
        n = self.weight(counts)
        ok = n > 0
        if not m or not ok.any():
            return out
        lo = _first_exceeding(counts, self.below, (n - 1) // 2)
        hi = _first_exceeding(counts, self.below, n // 2)
        out[ok] = ((self.values[lo] + self.values[hi]) / 2)[ok]
        return out

    def a12(self, counts: np.ndarray, chal: AllRule, chal_counts: np.ndarray) -> np.ndarray:
        """`weighted_a12` of `chal` (resampled by `chal_counts`) against these runs."""
        out = np.full(len(counts), np.nan)
        if not len(self.values) or not len(chal.values):
            return out
        nb, nc = self.weight(counts).astype(float), chal.weight(chal_counts).astype(float)
        ok = (nb > 0) & (nc > 0)
        if not ok.any():
            return out
        # twice[j, r]: the baseline entries of run r below challenger value j, twice, plus
        # those tied with it; summed over each challenger run's entries
        left = np.searchsorted(self.values, chal.values, side="left")
        right = np.searchsorted(self.values, chal.values, side="right")
        twice = (self.below[:, left] + self.below[:, right]).T
        table = np.zeros((len(chal.below), len(self.below)), dtype=np.int64)
        np.add.at(table, chal.run_of, twice)
        wins = np.einsum("bc,cr,br->b", chal_counts, table, counts) / 2
        with np.errstate(invalid="ignore", divide="ignore"):  # the rows of no weight: NaN
            out[ok] = (wins / (nb * nc))[ok]
        return out


def run_data(store: Any, label: str) -> list[dict[str, Any]]:
    """`summary.json`'s per-run lists of one algorithm: for each run (by run id) its
    hall-of-fame scores best first, the current validation fitness of each entry (None
    where not validated) and the index of its final champion (None if not kept)."""
    validated = dict(store.validation(label))
    runs: dict[int, dict[str, Any]] = {
        r["run_id"]: {"scores": [], "values": [], "final": None}
        for r in store.runs()
        if r["algorithm"] == label
    }
    rows = store.db.execute(
        "SELECT h.entry_id, h.run_id, h.score, h.ended_by FROM hall_of_fame h JOIN runs r"
        " USING (run_id) WHERE r.algorithm = ? ORDER BY h.run_id, h.score DESC, h.adopted_at",
        (label,),
    ).fetchall()
    for entry_id, run_id, score, ended_by in rows:
        run = runs[run_id]
        if ended_by == "end":
            run["final"] = len(run["scores"])
        run["scores"].append(float(score))
        run["values"].append(validated.get(entry_id))
    return list(runs.values())
