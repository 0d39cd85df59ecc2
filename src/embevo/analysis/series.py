"""A run's slot columns reduced to what a figure of a few thousand pixels can show.

`dynamics_series` reads one run's champion fitness, re-evaluation count and new-champion
events in chunks of whole bins, and keeps per bin of `width` consecutive slots:

- the champion fitness at the bin's first, lowest, highest and last slot (the "M4"
  reduction: a line through them covers, column by column, exactly what a line through
  every slot covers, and joins the bins where the full line does);
- the depths its re-evaluation bars reach: the depth that a share 0, 1/8, ..., 1 of the
  bin's slots reach (`LEVELS`; share 0 is the deepest, 1 the shallowest). A figure shades
  each band between two of them as much as the bars cover it (a bar of one slot is a
  small fraction of a pixel wide there), so the reduced figure is shaded as the full one;
- the first slot of a new champion, if the bin has one (its tick).

A run of at most `2 * bins` slots keeps every slot (`width` 1: the series are the rows
themselves, so short runs' figures are exactly what they were). Memory is bounded by
the chunk (`CHUNK_ROWS` rows of 4 floats, 2 MB) and the bins, whatever the run's length.
"""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass

import numpy as np

BINS = 2000  # about twice the figure's width in pixels
LEVELS = 8  # bands of the re-evaluation bars within a bin
CHUNK_ROWS = 65536


@dataclass(frozen=True)
class DynamicsSeries:
    slots: np.ndarray  # the slots of the champion line's points
    champion: np.ndarray  # champion fitness at them (nan before a first champion)
    bar_edges: np.ndarray  # bins' left edges, then the last one's right edge
    bar_depths: np.ndarray  # (bins, LEVELS + 1): the depth a share k / LEVELS of it reaches
    new_champions: np.ndarray  # slots of the ticks
    width: int  # slots per bin


def bin_width(slots: int, bins: int) -> int:
    """1 (every slot kept) up to `2 * bins` slots, else the width that makes `bins` bins."""
    return 1 if slots <= 2 * bins else -(-slots // bins)


def bar_levels(depths: np.ndarray) -> np.ndarray:
    """(bins, LEVELS + 1): per row of `depths` (nan: no slot), the depth that a share
    0, 1 / LEVELS, ..., 1 of its slots reach (at least one slot reaches share 0's)."""
    ranked = -np.sort(-np.where(np.isnan(depths), -np.inf, depths), axis=1)  # deepest first
    counts = (~np.isnan(depths)).sum(axis=1)[:, None]
    shares = np.arange(LEVELS + 1) / LEVELS
    index = np.clip(np.ceil(shares[None, :] * counts).astype(int) - 1, 0, counts - 1)
    return np.take_along_axis(ranked, index, axis=1)


def reduce_chunk(rows: np.ndarray, width: int) -> tuple[np.ndarray, ...]:
    """(point indices, bar depths, tick indices, bin starts) of `rows` (slot, champion,
    re-evaluations, new champion: one row a slot), cut into bins of `width` rows."""
    n = len(rows)
    bins = -(-n // width)
    padded = np.full((bins * width, 4), np.nan)
    padded[:n] = rows
    cells = padded.reshape(bins, width, 4)
    starts = np.arange(bins) * width
    champion = cells[:, :, 1]
    lasts = np.minimum(starts + width, n) - 1
    low = np.where(np.isnan(champion), np.inf, champion).argmin(axis=1)
    high = np.where(np.isnan(champion), -np.inf, champion).argmax(axis=1)
    points = np.unique(np.concatenate([starts, starts + low, starts + high, lasts]))
    depths = bar_levels(cells[:, :, 2])
    new = cells[:, :, 3] == 1
    has_tick = new.any(axis=1)
    ticks = (starts + new.argmax(axis=1))[has_tick]
    return points, depths, ticks, starts


def dynamics_series(
    db: sqlite3.Connection, run_id: int, *, bins: int | None = None
) -> DynamicsSeries:
    """The series of one run's dynamics figure (module docstring; `bins` default `BINS`)."""
    total = db.execute("SELECT COUNT(*) FROM slots WHERE run_id = ?", (run_id,)).fetchone()[0]
    width = bin_width(total, BINS if bins is None else bins)
    chunk = width * max(1, CHUNK_ROWS // width)  # whole bins in every chunk
    cursor = db.execute(
        "SELECT slot, champion_fitness, reevaluations, event IN ('initial', 'adopted')"
        " FROM slots WHERE run_id = ? ORDER BY slot",
        (run_id,),
    )
    slots, champion, edges, depths, ticks = [], [], [], [], []
    last_slot = None
    while rows := cursor.fetchmany(chunk):
        block = np.array(rows, dtype=np.float64)  # a NULL champion becomes nan
        points, depth, tick, starts = reduce_chunk(block, width)
        slots.append(block[points, 0])
        champion.append(block[points, 1])
        edges.append(block[starts, 0] - 0.5)
        depths.append(depth)
        ticks.append(block[tick, 0])
        last_slot = block[-1, 0]
    if last_slot is not None:
        edges.append(np.array([last_slot + 0.5]))

    def joined(parts: list[np.ndarray], dtype: type) -> np.ndarray:
        return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype=dtype)

    return DynamicsSeries(
        slots=joined(slots, np.int64),
        champion=joined(champion, np.float64),
        bar_edges=joined(edges, np.float64),
        bar_depths=np.concatenate(depths).astype(np.int64)
        if depths
        else np.zeros((0, LEVELS + 1), dtype=np.int64),
        new_champions=joined(ticks, np.int64),
        width=width,
    )


def lineage_shares(
    db: sqlite3.Connection, run_ids: list[int], *, bins: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(first slot of each bin, shares (robots + 1, bins)): the share of the robot-slots of
    these runs (one swarm's robots) in each bin that ran a genome of lineage k (the robot
    where its ancestry began), the last row for inactive robots. Counted in SQL, so the
    memory is the bins'; with `width` 1 (a run of at most `2 * bins` slots) each bin is
    one slot, and the shares are those of each slot."""
    marks = ",".join("?" * len(run_ids))
    total = db.execute(
        f"SELECT COUNT(*) FROM lineage WHERE run_id IN ({marks})", run_ids
    ).fetchone()[0]
    width = bin_width(total // max(1, len(run_ids)), BINS if bins is None else bins)
    rows = db.execute(
        f"SELECT slot / ? AS bin, MIN(slot), CASE WHEN origin < 0 THEN -1 ELSE origin END,"
        f" COUNT(*) FROM lineage WHERE run_id IN ({marks}) GROUP BY bin, 3 ORDER BY bin",
        [width, *run_ids],
    ).fetchall()
    n = len(run_ids)
    if not rows:
        return np.zeros(0, dtype=np.int64), np.zeros((n + 1, 0))
    data = np.array(rows, dtype=np.int64)
    index = np.unique(data[:, 0])
    column = np.searchsorted(index, data[:, 0])
    counts = np.zeros((n + 1, len(index)), dtype=np.int64)
    np.add.at(counts, (np.where(data[:, 2] < 0, n, data[:, 2]), column), data[:, 3])
    starts = np.full(len(index), np.iinfo(np.int64).max)
    np.minimum.at(starts, column, data[:, 1])
    return starts, counts / counts.sum(axis=0)
