"""Learning curves across runs (`learning-curves.png`), as the field's tools draw them.

Per algorithm, three panels over the evaluation slots: the champion's fitness, the
mutation step size sigma (as pycma's `cma.plot` shows it, on a log scale) and the hall of
fame's size, each as the median across the units (the runs; in a swarm experiment the
swarms, each the mean over its robots that have a champion, its hall the sum of theirs) with the interquartile
band. On a reproduce folder the units are the runs of every seed, and each seed's median
is drawn thin.

Memory is bounded by the figure's resolution, not the runs' length: SQLite reduces each
run to at most `2 * BINS` bins of equal slots in one grouped query (the means of the
champion's fitness and of sigma over each bin's slots, and its count of new champions),
so a million-slot database plots in seconds; a run of at most `2 * BINS` slots keeps
every slot. The hall's size at a slot is the number of champions crowned up to it (each
reign becomes one entry when it ends; `hall_of_fame_size` caps it).
"""

from __future__ import annotations

import sqlite3
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from embevo.analysis.series import BINS, bin_width
from embevo.parameters import PAPER_FITNESS, setting
from embevo.text import plural


@dataclass(frozen=True)
class Curves:
    """The units' series of one algorithm, on a common grid of bins."""

    slots: np.ndarray  # (bins,): each bin's last slot
    champion: np.ndarray  # (units, bins): mean champion fitness (nan: none, or not run)
    sigma: np.ndarray  # (units, bins): mean sigma
    hall: np.ndarray  # (units, bins): hall-of-fame entries so far
    unit: str  # "run" or "swarm"


def algorithm_curves(
    db: sqlite3.Connection,
    label: str,
    *,
    slots: int,
    hall_cap: int | None = None,
    bins: int = BINS,
) -> Curves | None:
    """The curves of algorithm `label` in one database (None if no slot has run yet);
    `slots` is the config's slots per run (it sets the bins, the same for every seed)."""
    width = bin_width(slots, bins)
    n_bins = -(-slots // width)
    runs = db.execute(
        "SELECT run_id, swarm FROM runs WHERE algorithm = ? ORDER BY run_id", (label,)
    ).fetchall()
    if not runs:
        return None
    run_ids = np.array([run_id for run_id, _ in runs], dtype=np.float64)
    champion = np.full((len(runs), n_bins), np.nan)
    sigma = np.full((len(runs), n_bins), np.nan)
    crowned = np.zeros((len(runs), n_bins))
    reached = np.full(len(runs), -1)  # each run's last bin
    # One row per (run, bin): the means over the bin's slots (AVG skips a NULL champion);
    # bins of one slot are the slots' own rows, read without grouping (the same values: the
    # mean of one value is that value), in half the time. The run and the bin come as one
    # number (run_id * bins + bin; with one slot a bin, doubled, plus the new-champion flag):
    # each column read costs a Python object per row, the most of the read.
    if width == 1:
        cursor = db.execute(
            "SELECT (s.run_id * ? + s.slot) * 2 + (s.event IN ('initial', 'adopted')),"
            " s.champion_fitness, s.sigma FROM slots s JOIN runs r USING (run_id)"
            " WHERE r.algorithm = ? AND s.slot < ?",
            (n_bins, label, n_bins),
        )
    else:
        cursor = db.execute(
            "SELECT s.run_id * ? + s.slot / ? AS bin, AVG(s.champion_fitness), AVG(s.sigma),"
            " SUM(s.event IN ('initial', 'adopted')) FROM slots s JOIN runs r USING (run_id)"
            " WHERE r.algorithm = ? AND s.slot < ? GROUP BY bin",
            (n_bins, width, label, n_bins * width),
        )
    while rows := cursor.fetchmany(65536):
        data = np.array(rows, dtype=np.float64)  # NULL champion: nan
        key = data[:, 0].astype(np.int64)
        if width == 1:
            crowned_now, key = key % 2, key // 2
        else:
            crowned_now = data[:, 3]
        k = np.searchsorted(run_ids, key // n_bins)  # each row's run (run_ids ascending)
        b = key % n_bins
        champion[k, b] = data[:, 1]
        sigma[k, b] = data[:, 2]
        crowned[k, b] = crowned_now
        np.maximum.at(reached, k, b)
    if reached.max() < 0:
        return None
    hall = np.cumsum(crowned, axis=1)
    if hall_cap is not None:
        hall = np.minimum(hall, hall_cap)
    hall[np.arange(n_bins)[None, :] > reached[:, None]] = np.nan  # not run yet
    slot_ends = np.minimum((np.arange(n_bins) + 1) * width, slots) - 1
    swarms = [s for _, s in runs]
    if all(s is None for s in swarms):
        return Curves(slot_ends, champion, sigma, hall, "run")
    groups = sorted({s for s in swarms if s is not None})
    member = np.array([groups.index(s) if s is not None else -1 for s in swarms])

    def over_swarms(values: np.ndarray, reduce: Any) -> np.ndarray:
        out = np.full((len(groups), n_bins), np.nan)
        for g in range(len(groups)):
            part = values[member == g]
            ok = ~np.isnan(part).all(axis=0)
            out[g, ok] = reduce(part[:, ok], axis=0)
        return out

    return Curves(
        slot_ends,
        over_swarms(champion, np.nanmean),
        over_swarms(sigma, np.nanmean),
        over_swarms(hall, np.nansum),
        "swarm",
    )


def pooled(curves: Sequence[Curves]) -> Curves:
    """The units of several databases (seeds) as one set of units (the same bins)."""
    return Curves(
        curves[0].slots,
        np.concatenate([c.champion for c in curves]),
        np.concatenate([c.sigma for c in curves]),
        np.concatenate([c.hall for c in curves]),
        curves[0].unit,
    )


def quartiles(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lower quartile, median, upper quartile) across units, bin by bin (nan where no
    unit has a value)."""
    out = np.full((3, values.shape[1]), np.nan)
    valid = (~np.isnan(values)).sum(axis=0)
    # `np.nanpercentile` along an axis with NaNs takes one Python call per bin; the bins with
    # the same number n of values are done at once instead: their values sorted (NaN last),
    # the first n rows are each bin's values without its NaNs, the same numbers it uses.
    ordered = np.sort(values, axis=0)
    for n in np.unique(valid[valid > 0]):
        bins = valid == n
        out[:, bins] = np.percentile(ordered[:n, bins], [25, 50, 75], axis=0)
    return out[0], out[1], out[2]


def fitness_label(config: Any, what: str = "champion fitness") -> str:
    """An axis label saying what the fitness is summed over, and its maximum when known."""
    steps = config["evaluation_steps"]
    if setting(config.data, "fitness") == PAPER_FITNESS:
        return f"{what}\n(sum over {steps:,} scored steps, max {steps:,})"
    return f"{what}\n(sum over {steps:,} steps of {config['fitness']})"


def validation_label(config: Any) -> str:
    """The validation fitness's axis label: a mean over the poses of sums over their steps."""
    steps = config["validation"]["steps"]
    if setting(config.data, "fitness") == PAPER_FITNESS:
        return (
            f"validation fitness (mean over the poses of the sum over {steps:,} steps,"
            f" max {steps:,})"
        )
    return f"validation fitness (mean over the poses of the sum over {steps:,} steps)"


def learning_curves_figure(
    config: Any,
    per_seed: dict[int, dict[str, Curves]],
    path: Path,
    *,
    title: str | None = None,
) -> Path | None:
    """Draw `learning-curves.png` from the curves of each seed's algorithms (one seed for
    an experiment); None when no algorithm has curves."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    from embevo.analysis.plots import LEARNING_CURVES, _save, colours
    from embevo.experiment.comparison import compared_or_reason

    labels = [label for label in config.algorithms if any(label in c for c in per_seed.values())]
    if not labels:
        return None
    palette = colours(list(config.algorithms), compared_or_reason(config)[0])
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 8))
    several = len(per_seed) > 1
    counts = []
    for label in labels:
        seeds = [c[label] for c in per_seed.values() if label in c]
        curves = pooled(seeds)
        counts.append(f"{label}: {plural(len(curves.champion), curves.unit)}")
        for ax, name in zip(axes, ("champion", "sigma", "hall"), strict=True):
            low, mid, high = quartiles(getattr(curves, name))
            ax.fill_between(curves.slots, low, high, color=palette[label], alpha=0.2, lw=0)
            ax.plot(curves.slots, mid, color=palette[label], lw=1.4, label=label)
            if several:  # each seed's median: one collection of thin lines, not a line each
                medians = [quartiles(getattr(one, name))[1] for one in seeds]
                ax.add_collection(
                    LineCollection(
                        [np.column_stack([curves.slots, m]) for m in medians],
                        colors=palette[label],
                        linewidths=0.5,
                        alpha=0.5,
                        capstyle="projecting",  # as a line's
                        joinstyle="round",
                        zorder=2,
                    )
                )
    unit = (
        "swarm" if any(c.unit == "swarm" for s in per_seed.values() for c in s.values()) else "run"
    )
    axes[0].set_ylabel(fitness_label(config))
    axes[1].set_ylabel("step size sigma")
    axes[1].set_yscale("log")
    axes[2].set_ylabel(
        "hall-of-fame entries\n" + ("(sum over the swarm)" if unit == "swarm" else "(of the run)")
    )
    axes[2].set_xlabel("evaluation slot")
    axes[0].legend(loc="lower right", fontsize=8)
    width = bin_width(config["slots"], BINS)
    across = f"median and interquartile band across {unit}s"
    if width > 1:
        across += f"; each point the mean over {width:,} slots"
    if several:
        across += f" of {len(per_seed)} seeds (thin: each seed's median)"
    if unit == "swarm":
        across += f"; a swarm: the mean over its {config['robots']} robots"
    axes[0].set_title(
        (title + "\n" if title else "") + across + "\n" + ", ".join(counts), fontsize=9
    )
    return _save(fig, path, LEARNING_CURVES)


def experiment_curves(store: Any) -> dict[str, Curves]:
    """The curves of every algorithm of an experiment that has them (mEDEA has no
    champion: left out)."""
    config = store.config()
    out = {}
    for label, spec in config.algorithms.items():
        if spec["type"] == "medea":
            continue
        curves = algorithm_curves(
            store.db, label, slots=config["slots"], hall_cap=spec.get("hall_of_fame_size")
        )
        if curves is not None:
            out[label] = curves
    return out


def experiment_figure(
    store: Any, folder: Path, curves: dict[str, Curves] | None = None
) -> Path | None:
    """`learning-curves.png` of one experiment into `folder`; `curves`: its
    `experiment_curves` when already read."""
    config = store.config()
    if curves is None:
        curves = experiment_curves(store)
    return learning_curves_figure(config, {config["seed"]: curves}, folder / "learning-curves.png")


def seeds_figure(
    folders: dict[int, Path], path: Path, *, known: dict[int, dict[str, Curves]] | None = None
) -> Path | None:
    """`learning-curves.png` across the seeds of a reproduce folder (seed -> experiment);
    `known`: the curves of seeds already read (as each seed ended), not read again."""
    from embevo.experiment.store import Store

    known = known or {}
    per_seed: dict[int, dict[str, Curves]] = {}
    config = None
    for seed, folder in folders.items():
        if seed in known and config is not None:  # read already: not opened again
            per_seed[seed] = known[seed]
            continue
        with Store(folder) as store:  # (the first seed's gives the config)
            config = store.config()
            per_seed[seed] = known[seed] if seed in known else experiment_curves(store)
    if config is None:
        return None
    return learning_curves_figure(config, per_seed, path)
