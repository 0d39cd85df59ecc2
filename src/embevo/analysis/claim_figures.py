"""Figures of the claims across seeds and across a sweep's grid (matplotlib, Agg, PNG).

- `ratio_figure`: the hall-of-fame ratio of each seed with its CI, the pooled mean's CI,
  1 (no difference) and the paper's 1.28.
- `forest_figure`: the validation effect of each seed with its CI, the pooled CI, 0 and
  minus the non-inferiority margin (a forest plot).
- `sweep_figures`: each claim's estimate across a sweep's grid: lines with CIs for one key,
  heatmaps (with the verdicts written in) for two.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from embevo.analysis.plots import FOREST, RATIO, _save  # noqa: E402
from embevo.experiment.comparison import DEFAULT  # noqa: E402

PAPER_RATIO = 2158 / 1691


def _per_seed_rows(
    seeds: list[int], claim: dict[str, Any], key: str
) -> tuple[list[str], np.ndarray, np.ndarray]:
    rows = [(s, c) for s, c in zip(seeds, claim["per_seed"], strict=True) if c is not None]
    names = [f"seed {s}" for s, _ in rows]
    values = np.array([c[key] for _, c in rows])
    cis = np.array([c["ci95"] for _, c in rows]).reshape(-1, 2)
    return names, values, cis


def _interval_plot(
    names: list[str],
    values: np.ndarray,
    cis: np.ndarray,
    pooled: float,
    pooled_ci: list[float],
    pooled_name: str,
    colour: str,
) -> tuple[plt.Figure, plt.Axes]:
    n = len(names)
    fig, ax = plt.subplots(figsize=(7, 1.2 + 0.32 * (n + 2)))
    y = np.arange(n, 0, -1) + 1
    ax.errorbar(
        values,
        y,
        xerr=[values - cis[:, 0], cis[:, 1] - values],
        fmt="o",
        color=colour,
        ms=4,
        capsize=2,
        lw=1,
    )
    ax.errorbar(
        [pooled],
        [0.5],
        xerr=[[pooled - pooled_ci[0]], [pooled_ci[1] - pooled]],
        fmt="D",
        color="k",
        ms=6,
        capsize=3,
        lw=2,
    )
    ax.set_yticks(list(y) + [0.5], names + [pooled_name])
    ax.set_ylim(-0.3, n + 1.7)
    return fig, ax


def ratio_figure(
    seeds: list[int], claim: dict[str, Any], path: Path, labels: tuple[str, str] | None = None
) -> Path:
    """`labels`: (baseline, challenger), the paper's pair by default."""
    base, chal = labels or (DEFAULT["baseline"], DEFAULT["challenger"])
    names, values, cis = _per_seed_rows(seeds, claim, "ratio")
    fig, ax = _interval_plot(
        names, values, cis, claim["ratio_mean"], claim["ci95"], "mean (pooled CI)", "tab:red"
    )
    ax.axvline(1.0, color="0.3", lw=1, ls="-", label="1: no difference")
    ax.axvline(PAPER_RATIO, color="tab:green", lw=1, ls="--", label="paper: 1.28")
    ax.set_xlabel(f"hall-of-fame size ratio {chal} / {base} (95% CI)")
    ax.set_title(
        f"larger_hall_of_fame: {claim['verdict']} ({claim['holds_in']} of {claim['of']} seeds)"
    )
    ax.legend(fontsize=7, loc="best")
    return _save(fig, path, RATIO)


def forest_figure(
    seeds: list[int], claim: dict[str, Any], path: Path, labels: tuple[str, str] | None = None
) -> Path | None:
    """`labels`: (baseline, challenger), the paper's pair by default."""
    base, chal = labels or (DEFAULT["baseline"], DEFAULT["challenger"])
    if claim["effect"] is None:
        return None
    names, values, cis = _per_seed_rows(seeds, claim, "effect")
    fig, ax = _interval_plot(
        names, values, cis, claim["effect"], claim["ci95"], "pooled", "tab:blue"
    )
    margin = claim["margin"]
    ax.axvline(0.0, color="0.3", lw=1, label="0: no difference")
    ax.axvline(-margin, color="tab:orange", lw=1.2, ls="--", label=f"- margin ({margin:.2f})")
    low = min(float(cis[:, 0].min()), claim["ci95"][0], -margin)
    ax.axvspan(low - abs(low) * 0.1 - 0.1, -margin, color="tab:orange", alpha=0.08)
    ax.set_xlabel(f"validation effect {chal} - {base}, difference of medians (95% CI)")
    ax.set_title(
        f"no_validation_loss: {claim['verdict']} ({claim['holds_in']} of {claim['of']} seeds)"
    )
    ax.legend(fontsize=7, loc="best")
    return _save(fig, path, FOREST)


# -- sweeps ---------------------------------------------------------------------------

CLAIM_AXES = {
    "larger_hall_of_fame": ("ratio_mean", "mean hall-of-fame ratio", 1.0),
    "no_validation_loss": ("effect", "validation effect (difference of medians)", 0.0),
}
VERDICT_MARK = {"holds": "H", "refuted": "R", "inconclusive": "?"}


def sweep_figures(sweep: dict[str, Any], folder: Path) -> list[Path]:
    """Each claim across the grid: lines for one key, a heatmap for two; none for more."""
    keys = list(sweep["grid"])
    if len(keys) not in (1, 2):
        return []
    made = []
    for claim, (field, label, neutral) in CLAIM_AXES.items():
        path = folder / f"sweep-{claim}.png"
        if len(keys) == 1:
            made.append(_lines(sweep, keys[0], claim, field, label, neutral, path))
        else:
            made.append(_heatmap(sweep, keys, claim, field, label, path))
    return [p for p in made if p is not None]


def _lines(
    sweep: dict[str, Any], key: str, claim: str, field: str, label: str, neutral: float, path: Path
) -> Path | None:
    values = sweep["grid"][key]
    cells = [c for c in sweep["cells"] if c["claims"][claim][field] is not None]
    if not cells:
        return None
    x = np.arange(len(values))
    est = np.array([c["claims"][claim][field] for c in cells])
    ci = np.array([c["claims"][claim]["ci95"] for c in cells])
    pos = np.array([values.index(c["params"][key]) for c in cells])
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.errorbar(pos, est, yerr=[est - ci[:, 0], ci[:, 1] - est], fmt="o-", capsize=3, color="k")
    ax.axhline(neutral, color="0.5", lw=1)
    if claim == "no_validation_loss":
        margins = np.array([c["claims"][claim]["margin"] for c in cells])
        ax.plot(pos, -margins, ls="--", color="tab:orange", label="- margin")
        ax.legend(fontsize=7)
    for p, e, c in zip(pos, est, cells, strict=True):
        ax.annotate(
            c["claims"][claim]["verdict"],
            (p, e),
            textcoords="offset points",
            xytext=(5, 5),
            fontsize=7,
        )
    ax.set_xticks(x, [str(v) for v in values])
    ax.set_xlabel(key)
    ax.set_ylabel(f"{label} (95% CI)")
    ax.set_title(f"{claim} across {key}")
    return _save(fig, path)


def heatmap_cells(
    sweep: dict[str, Any], keys: list[str], claim: str, field: str
) -> tuple[np.ma.MaskedArray, list[list[str]]]:
    """A claim's field over a two-key grid, masked where the cell has no value or is
    inconclusive (no result to paint), and each cell's text (value, CI, verdict)."""
    rows, cols = sweep["grid"][keys[0]], sweep["grid"][keys[1]]
    grid = np.full((len(rows), len(cols)), np.nan)
    undecided = np.ones(grid.shape, dtype=bool)
    marks = [["" for _ in cols] for _ in rows]
    for cell in sweep["cells"]:
        i, j = rows.index(cell["params"][keys[0]]), cols.index(cell["params"][keys[1]])
        c = cell["claims"][claim]
        if c[field] is not None:
            grid[i, j] = c[field]
            undecided[i, j] = c["verdict"] == "inconclusive"
            marks[i][j] = (
                f"{c[field]:.2f}\n[{c['ci95'][0]:.2f}, {c['ci95'][1]:.2f}]\n{c['verdict']}"
            )
    return np.ma.masked_where(undecided | ~np.isfinite(grid), grid), marks


def _heatmap(
    sweep: dict[str, Any], keys: list[str], claim: str, field: str, label: str, path: Path
) -> Path:
    rows, cols = sweep["grid"][keys[0]], sweep["grid"][keys[1]]
    shown, marks = heatmap_cells(sweep, keys, claim, field)
    grid = shown.filled(np.nan)
    fig, ax = plt.subplots(figsize=(max(5.5, 2.2 + 1.5 * len(cols)), 1.8 + 0.9 * len(rows)))
    finite = shown.compressed()
    centre = 1.0 if claim == "larger_hall_of_fame" else 0.0
    span = float(np.max(np.abs(finite - centre))) if finite.size else 1.0
    # An inconclusive cell is no result: it is painted grey, off the colour scale.
    cmap = plt.get_cmap("RdBu").with_extremes(bad="0.85")
    image = ax.imshow(shown, cmap=cmap, vmin=centre - span, vmax=centre + span, aspect="auto")
    for i in range(len(rows)):
        for j in range(len(cols)):
            dark = np.isfinite(grid[i, j]) and abs(grid[i, j] - centre) > 0.6 * span
            ax.text(
                j,
                i,
                marks[i][j],
                ha="center",
                va="center",
                fontsize=7,
                color="w" if dark else "k",
            )
    ax.set_xticks(range(len(cols)), [str(v) for v in cols])
    ax.set_yticks(range(len(rows)), [str(v) for v in rows])
    ax.set_xlabel(keys[1])
    ax.set_ylabel(keys[0])
    ax.set_title(f"{claim}: {label}, 95% CI, verdict", fontsize=9)
    bar = fig.colorbar(image, ax=ax)
    bar.set_label(f"{label}\n(decided cells; grey: inconclusive)", fontsize=8)
    return _save(fig, path)
