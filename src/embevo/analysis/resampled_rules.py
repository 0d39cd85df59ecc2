"""The cutoff rules' statistics (`paper`, `fraction`) of every resample at once, compiled:
each resample's selection, both medians and A12 in one walk of its entries, with no
(resamples x entries) array in between. The same numbers as `selection.select` and
`selection.Weighed`, exactly: the same integer sums, the same final divisions (a test
holds them equal)."""

from __future__ import annotations

import numpy as np
from numba import njit

from embevo.analysis.selection import Runs

_jit = njit(cache=True, nogil=True, error_model="numpy")


@_jit
def _stops(counts: np.ndarray, run_of: np.ndarray, cutoff: np.ndarray) -> tuple:
    """Per row, the first entry (best score first) whose weight so far (each entry its
    run's count) reaches the row's cutoff (the number of entries if none does), and the
    weight that entry keeps: the cutoff less the weight of the entries before it."""
    rows, n = counts.shape[0], run_of.shape[0]
    stop = np.empty(rows, dtype=np.int64)
    left = np.empty(rows, dtype=np.int64)
    for b in range(rows):
        acc = 0
        stop[b] = n
        for e in range(n):
            w = counts[b, run_of[e]]
            if acc + w >= cutoff[b]:
                stop[b] = e
                break
            acc += w
        left[b] = cutoff[b] - acc
    return stop, left


@_jit
def _weigh(counts, b, entry, run, stop, left, cum) -> int:
    """Row b's weight of each kept entry (in value order) summed along into `cum` (its
    first element 0); returns the row's total."""
    acc = 0
    cum[0] = 0
    for j in range(entry.shape[0]):
        e = entry[j]
        if e < stop[b]:
            acc += counts[b, run[j]]
        elif e == stop[b]:
            acc += left[b]
        cum[j + 1] = acc
    return acc


@_jit
def _median(values, cum, n) -> float:
    """The median of the values each repeated its weight's times (`cum` as `_weigh` makes
    it); NaN for no weight."""
    m = values.shape[0]
    if m == 0 or n <= 0:
        return np.nan
    lo = 0
    while lo < m and cum[lo + 1] <= (n - 1) // 2:
        lo += 1
    hi = lo
    while hi < m and cum[hi + 1] <= n // 2:
        hi += 1
    return (values[min(lo, m - 1)] + values[min(hi, m - 1)]) / 2


@_jit
def _rows(vb, eb, rb, cb, sb, lb, vc, ec, rc, cc, sc, lc, below, upto):
    """Per row: the baseline's and the challenger's medians and A12 (`below`/`upto`: the
    baseline's values below / up to each challenger value)."""
    rows = cb.shape[0]
    med_b, med_c, a12 = np.empty(rows), np.empty(rows), np.empty(rows)
    cum_b = np.empty(vb.shape[0] + 1, dtype=np.int64)
    cum_c = np.empty(vc.shape[0] + 1, dtype=np.int64)
    for b in range(rows):
        nb = _weigh(cb, b, eb, rb, sb, lb, cum_b)
        nc = _weigh(cc, b, ec, rc, sc, lc, cum_c)
        med_b[b] = _median(vb, cum_b, nb)
        med_c[b] = _median(vc, cum_c, nc)
        if vb.shape[0] == 0 or vc.shape[0] == 0 or nb <= 0 or nc <= 0:
            a12[b] = np.nan
            continue
        twice = 0
        for j in range(vc.shape[0]):
            w = cum_c[j + 1] - cum_c[j]
            if w:
                twice += w * (cum_b[below[j]] + cum_b[upto[j]])
        a12[b] = (np.float64(twice) / 2) / (np.float64(nb) * np.float64(nc))
    return med_b, med_c, a12


def _kept(runs: Runs, counts: np.ndarray, cutoff: np.ndarray) -> tuple:
    """(values, entries, their runs) of the entries some row weighs (up to the furthest
    stop), in value order, and each row's (stop, left)."""
    stop, left = _stops(counts, runs.run_of.astype(np.int64), cutoff.astype(np.int64))
    reach = min(int(stop.max()) + 1, len(runs.run_of)) if len(stop) else 0
    keep = runs.by_value
    keep = keep[keep < reach]
    return runs.value[keep], keep.astype(np.int64), runs.run_of[keep].astype(np.int64), stop, left


def cutoff_statistics(
    base: Runs, chal: Runs, cut_b: np.ndarray, cut_c: np.ndarray, cb: np.ndarray, cc: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(effect: the challenger's median less the baseline's, A12) per row of the resamples
    `cb`, `cc` (counts per run), each row selecting up to its cutoff (`cut_b`, `cut_c`)."""
    cb, cc = np.ascontiguousarray(cb, dtype=np.int64), np.ascontiguousarray(cc, dtype=np.int64)
    vb, eb, rb, sb, lb = _kept(base, cb, cut_b)
    vc, ec, rc, sc, lc = _kept(chal, cc, cut_c)
    below = np.searchsorted(vb, vc, side="left").astype(np.int64)
    upto = np.searchsorted(vb, vc, side="right").astype(np.int64)
    med_b, med_c, a12 = _rows(vb, eb, rb, cb, sb, lb, vc, ec, rc, cc, sc, lc, below, upto)
    return med_c - med_b, a12


def warm() -> None:
    """Compile the rules' kernels into numba's disk cache (the types every call hands them)."""
    runs = Runs.of_values([1.0, 2.0])
    counts = np.ones((1, 2), dtype=np.int64)
    cutoff = np.ones(1, dtype=np.int64)
    cutoff_statistics(runs, runs, cutoff, cutoff, counts, counts)


if __name__ == "__main__":  # `make venv`: compile into numba's cache now, not at a first report
    import time

    start = time.process_time()
    warm()
    print(
        f"embevo: the statistics' compiled rules are ready ({time.process_time() - start:.1f} s CPU)"
    )
