"""The paper's figures, from an experiment's database (matplotlib, Agg, PNG files).

- `dynamics_figure`: Fig. 4/5, one run's evolution: champion fitness over slots on top,
  the champion's re-evaluation count drawn downward below, a tick at each new champion.
- `validation_density_figure`: Fig. 6, the density of the validation fitness of the
  validated hall-of-fame entries of each algorithm, on one plot.
- `trajectory_figure`: Fig. 8/9, a controller's trajectories from the reference poses.
- with several robots per run: `lineage_figure`, `mean_champion_figure` (over the active
  robots) and `active_robots_figure` (the share of robots still running a genome: mEDEA's
  swarms can go extinct).

Each algorithm keeps one colour in every figure (`colours`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.image import imsave  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402

from embevo.analysis.reigns import longest_reign_run  # noqa: E402
from embevo.analysis.series import dynamics_series, lineage_shares  # noqa: E402
from embevo.errors import EmbevoError  # noqa: E402
from embevo.experiment.comparison import DEFAULT, compared_or_reason  # noqa: E402
from embevo.experiment.store import Store  # noqa: E402

PAIR_COLOURS = ("C0", "C3")  # the baseline's and the challenger's: blue and red, as in the paper


def colours(labels: list[str], compared: tuple[str, str] | None = None) -> dict[str, str]:
    """One colour per algorithm label, the same in every figure of an experiment: the two
    compared (`compared`: (baseline, challenger), the paper's pair by default) keep the
    paper's, the others take the next free colours in label order."""
    pair = compared or (DEFAULT["baseline"], DEFAULT["challenger"])
    fixed = dict(zip(pair, PAIR_COLOURS, strict=True))
    taken = {c for label, c in fixed.items() if label in labels}
    free = (f"C{k}" for k in range(2, 100) if f"C{k}" not in taken)
    return {label: fixed[label] if label in fixed else next(free) for label in labels}


def store_colours(store: Store, labels: list[str]) -> dict[str, str]:
    """`colours` of an experiment's labels, its compared pair first (the config's [compare])."""
    return colours(labels, compared_or_reason(store.config())[0])


# zlib's fastest level: the same pixels as its default (6), a PNG some 10-20% larger,
# written in a fraction of the time (the encoding was about a tenth of a figure's cost)
PNG = {"compress_level": 1}


DPI = 110


@dataclass(frozen=True)
class Margins:
    """A figure kind's fixed layout: the margins in inches (so that a figure whose height
    follows its rows keeps them) and the space between stacked axes (a share of their
    height). What `tight_layout` found for the paper's figures, with a little room."""

    left: float
    right: float
    bottom: float
    top: float
    hspace: float = 0.2

    def apply(self, fig: plt.Figure) -> None:
        width, height = fig.get_size_inches()
        fig.subplots_adjust(
            left=self.left / width,
            right=1 - self.right / width,
            bottom=self.bottom / height,
            top=1 - self.top / height,
            hspace=self.hspace,
        )


# Each figure kind of a reproduce, laid out as tight_layout lays out the widest of the
# paper's (10 seeds and --quick): a figure is then as wide whatever its tick labels.
DYNAMICS = Margins(left=0.96, right=0.15, bottom=0.59, top=0.37, hspace=0.105)
LEARNING_CURVES = Margins(left=0.96, right=0.15, bottom=0.59, top=0.53, hspace=0.1)
DENSITY = Margins(left=0.76, right=0.15, bottom=0.59, top=0.15)
TRAJECTORIES = Margins(left=0.24, right=1.27, bottom=0.59, top=0.37)  # the legend at right
RATIO = Margins(left=1.47, right=0.16, bottom=0.59, top=0.37)
FOREST = Margins(left=0.99, right=0.16, bottom=0.59, top=0.37)


def _save(fig: plt.Figure, path: Path, margins: Margins | None = None) -> Path:
    """Lay the figure out, write it as a PNG at the figures' resolution and free it.
    `margins`: the kind's fixed layout instead of `tight_layout` (a third of a figure's
    cost), kept if every text lands inside the figure, else the figure is laid out tight.
    With fixed margins the figure is drawn once, checked, then written from the drawn
    pixels (as `savefig` writes them), its titles fixed where their automatic placement
    puts them when nothing rises above the axes (`_fixed_titles`: the placement costs a
    tenth of the drawing)."""
    if margins is None:
        fig.tight_layout()
        fig.savefig(path, dpi=DPI, pil_kwargs=PNG)
        plt.close(fig)
        return path
    fig.set_dpi(DPI)  # the check then measures the texts as drawn (their cached sizes)
    margins.apply(fig)
    fixed = _fixed_titles(fig)
    fig.canvas.draw()
    if not _titles_clear(fig, fixed):  # placed as matplotlib places them, and drawn again
        for ax in fixed:
            ax._autotitlepos = True
        fig.canvas.draw()
    if _texts_inside(fig):
        imsave(path, fig.canvas.buffer_rgba(), format="png", dpi=DPI, pil_kwargs=dict(PNG))
    else:
        fig.tight_layout()
        fig.savefig(path, dpi=DPI, pil_kwargs=PNG)
    plt.close(fig)
    return path


def _fixed_titles(fig: plt.Figure) -> list[plt.Axes]:
    """The axes whose title is fixed at the top of the axes (y = 1) for the drawing: those
    with a title, their ticks and label below, no twin, child or aligned title. Matplotlib
    otherwise moves the title up only past what rises above the axes, which
    `_titles_clear` checks after the drawing."""
    titles = fig._align_label_groups["title"]
    fixed = []
    for ax in fig.axes:
        if not any(t.get_text() for t in (ax.title, ax._left_title, ax._right_title)):
            continue
        if ax._autotitlepos is False or ax.child_axes:  # placed by hand, or has children
            continue
        if len(ax._twinned_axes.get_siblings(ax)) > 1 or len(titles.get_siblings(ax)) > 1:
            continue
        if not _x_axis_below(ax):
            continue
        ax._autotitlepos = False
        fixed.append(ax)
    return fixed


def _x_axis_below(ax: plt.Axes) -> bool:
    """Whether nothing of the axes' x axis is drawn at its top (ticks, tick labels, label)."""
    if ax.xaxis.get_label_position() != "bottom":
        return False
    for kw in (ax.xaxis._major_tick_kw, ax.xaxis._minor_tick_kw):
        if kw.get("tick2On", matplotlib.rcParams["xtick.top"]):
            return False
        if kw.get("label2On", matplotlib.rcParams["xtick.labeltop"]):
            return False
    return True


def _titles_clear(fig: plt.Figure, fixed: list[plt.Axes]) -> bool:
    """Whether the fixed titles of the figure as just drawn are where matplotlib's own
    placement puts them: above the axes and clear of the y axis' offset text (else it
    moves them up)."""
    renderer = fig.canvas.get_renderer()
    for ax in fixed:
        top = ax.get_window_extent(renderer).ymax
        offset = ax.yaxis.offsetText
        for title in (ax.title, ax._left_title, ax._right_title):
            if not title.get_text():
                continue
            box = title.get_window_extent(renderer)
            if box.ymin < top:
                return False
            if offset.get_visible() and offset.get_text():
                below = offset.get_tightbbox(renderer)
                if Bbox.intersection(below, title.get_tightbbox(renderer)) is not None:
                    return False
    return True


def _texts_inside(fig: plt.Figure) -> bool:
    """Whether every text of the figure as just drawn (titles, axis labels, the tick labels
    in view, legends) lies inside it: read from the artists the drawing placed, without
    the tick layout that `tight_layout` does again."""
    renderer = fig.canvas.get_renderer()
    box = fig.bbox
    texts: list = []
    for ax in fig.axes:
        texts += [ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label]
        texts += [ax.xaxis.offsetText, ax.yaxis.offsetText]
        for axis, (low, high) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            low, high = min(low, high), max(low, high)
            for tick in [*axis.majorTicks, *axis.minorTicks]:
                if low <= tick.get_loc() <= high:
                    texts += [tick.label1, tick.label2]
        legend = ax.get_legend()
        if legend is not None:
            texts.append(legend)
    for artist in texts:
        if not artist.get_visible() or (hasattr(artist, "get_text") and not artist.get_text()):
            continue
        extent = artist.get_window_extent(renderer)
        if extent.x0 < box.x0 - 1 or extent.x1 > box.x1 + 1:
            return False
        if extent.y0 < box.y0 - 1 or extent.y1 > box.y1 + 1:
            return False
    return True


def downward_count(value: float, _position: object = None) -> str:
    """A tick label of a count drawn downward: no sign, and no "-0"."""
    return f"{abs(value):.0f}"


def dynamics_figure(store: Store, label: str, path: Path, *, colour: str = "C0") -> Path | None:
    """Fig. 4/5 of the run of `label` with the longest champion reign. A run longer than a
    few thousand slots is drawn from its reduction to the figure's resolution
    (`analysis.series`): read in chunks, in bounded memory, and looking the same."""
    found = longest_reign_run(store, label)
    if found is None:
        return None
    _, run_id = found
    run_index = next(r["run_index"] for r in store.runs() if r["run_id"] == run_id)
    series = dynamics_series(store.db, run_id)
    slots, champion = series.slots, series.champion
    fig, (top, bottom) = plt.subplots(
        2, 1, sharex=True, figsize=(9, 5), gridspec_kw={"height_ratios": [2, 1]}
    )
    top.step(slots, champion, where="post", color=colour, lw=1)
    new = series.new_champions
    top.plot(
        new,
        np.full(len(new), np.nanmax(champion) * 1.05 if len(champion) else 1),
        "|",
        color="k",
        ms=6,
    )
    from embevo.analysis.learning_curves import fitness_label

    top.set_ylabel(fitness_label(store.config()))
    top.set_title(f"{label}: run {run_index} (the longest champion reign); ticks: new champions")
    # One filled outline of width-1 bars centred on the slots: a single artist, where a bar
    # per slot made a million-slot run's figure take hours (fill_between: its limits come
    # from numpy; a stairs patch's walk every segment). In a reduced figure, each bin's bar
    # is as deep as its shallowest slot; below it, bands as dark as the share of slots
    # reaching them, as the full figure's anti-aliased bars shade a pixel.
    edges = series.bar_edges if len(series.bar_edges) else np.zeros(2)
    x = np.repeat(edges, 2)[1:-1]
    levels = series.bar_depths
    bottom.fill_between(x, np.repeat(-levels[:, -1], 2), 0, color="0.4", lw=0)
    if series.width > 1:
        shares = levels.shape[1] - 1
        for k in range(shares):
            deep, shallow = np.repeat(-levels[:, k], 2), np.repeat(-levels[:, k + 1], 2)
            alpha = (k + 0.5) / shares
            bottom.fill_between(x, deep, shallow, color="0.4", alpha=alpha, lw=0)
    bottom.set_ylabel("re-evaluations")
    bottom.set_xlabel("evaluation slot")
    bottom.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(downward_count))
    return _save(fig, path, DYNAMICS)


def validation_density_figure(store: Store, labels: list[str], path: Path) -> Path | None:
    """Fig. 6 of the current validation's best `top` entries (the paper's selection)."""
    from embevo.analysis.light_stats import gaussian_density
    from embevo.experiment.validate import current_validation

    palette = store_colours(store, labels)
    fig, ax = plt.subplots(figsize=(7, 4))
    drawn = False
    for label in labels:
        values = np.array(current_validation(store, label))
        if len(values) < 2:
            continue
        drawn = True
        grid = np.linspace(values.min(), values.max(), 200)
        if np.ptp(values) > 0:
            ax.plot(
                grid,
                gaussian_density(values, grid),
                color=palette[label],
                label=f"{label} (n={len(values)})",
            )
        ax.hist(values, bins=30, density=True, alpha=0.25, color=palette[label])
    if not drawn:
        plt.close(fig)
        return None
    from embevo.analysis.learning_curves import validation_label

    ax.set_xlabel(validation_label(store.config()))
    ax.set_ylabel("density")
    ax.legend()
    return _save(fig, path, DENSITY)


def trajectory_figure(
    arena,
    robot,
    genome: list[float],
    title: str,
    path: Path,
    *,
    steps: int,
    brain: dict | None = None,
) -> Path:
    from embevo.sim import BatchWorld

    poses = np.array([[p.x, p.y, p.heading] for p in arena.poses], dtype=np.float64)
    world = BatchWorld(arena, robot, len(poses), **(brain or {}))
    world.reset(poses)
    genomes = np.repeat(np.asarray(genome, dtype=np.float64)[None, :], len(poses), axis=0)
    fitness, trajectory = world.run_slot(genomes, 0, steps, trajectory=True)
    from embevo.sim.render import draw_arena

    fig, ax = plt.subplots(figsize=(8, 6))
    # Walls, disc obstacles, the numbered start poses and the paths, axes in metres.
    draw_arena(arena, ax=ax, robot=robot, trajectories=trajectory, title=title)
    paths = [line for line in ax.get_lines() if line.get_linestyle() == "-"]
    ax.legend(
        paths,
        [f"pose {name}: {fitness[k]:.1f}" for k, name in enumerate(arena.pose_names)],
        fontsize=8,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),  # beside the arena: it hides no path
        title="start: validation fitness",
        title_fontsize=8,
    )
    return _save(fig, path, TRAJECTORIES)


def lineage_figure(store: Store, label: str, path: Path) -> Path | None:
    """How lineages spread in the first swarm of `label`: the share of its robots running a
    genome of each lineage (the robot where that ancestry began), slot by slot."""
    robots = [r for r in store.runs() if r["algorithm"] == label and r["swarm"] == 0]
    if not robots:
        return None
    # counted per slot in SQL (per bin of slots in a run of more than 4,000: the mean share)
    slots, shares = lineage_shares(store.db, [r["run_id"] for r in robots])
    if not len(slots):
        return None
    n = len(robots)
    fig, ax = plt.subplots(figsize=(9, 4))
    colours = [plt.cm.tab20(k % 20) for k in range(n)] + ["0.85"]
    names = [f"robot {k}" for k in range(n)] + ["inactive"]
    ax.stackplot(slots, shares, colors=colours, labels=names, step="post")
    ax.set_xlim(slots[0], slots[-1])
    ax.set_ylim(0, 1)
    ax.set_xlabel("slot")
    ax.set_ylabel("share of the swarm")
    ax.set_title(f"{label}: lineages in swarm 0 ({n} robots)")
    ax.legend(fontsize=6, ncol=2, loc="center left", bbox_to_anchor=(1.0, 0.5))
    return _save(fig, path)


def mean_champion_figure(store: Store, labels: list[str], path: Path) -> Path:
    """The mean champion fitness over the active robots (and runs) of each algorithm, slot by
    slot: an inactive mEDEA robot's last value is stale, so it does not count."""
    palette = store_colours(store, labels)
    fig, ax = plt.subplots(figsize=(9, 4))
    for label in labels:
        rows = store.db.execute(
            "SELECT s.slot, AVG(COALESCE(s.champion_fitness, 0)) FROM slots s JOIN runs r USING (run_id)"
            " WHERE r.algorithm = ? AND s.kind != 'inactive' GROUP BY s.slot ORDER BY s.slot",
            (label,),
        ).fetchall()
        if rows:
            slots, means = zip(*rows, strict=True)
            ax.plot(slots, means, color=palette[label], label=label, lw=1.2)
    ax.set_xlabel("slot")
    from embevo.analysis.learning_curves import fitness_label

    ax.set_ylabel(fitness_label(store.config(), "mean champion fitness (active robots)"))
    ax.legend()
    return _save(fig, path)


def active_share(store: Store, label: str) -> tuple[np.ndarray, np.ndarray]:
    """(slots, share of `label`'s robots over all its runs that ran a genome in each slot)."""
    rows = store.db.execute(
        "SELECT s.slot, AVG(s.kind != 'inactive') FROM slots s JOIN runs r USING (run_id)"
        " WHERE r.algorithm = ? GROUP BY s.slot ORDER BY s.slot",
        (label,),
    ).fetchall()
    if not rows:
        return np.zeros(0, dtype=int), np.zeros(0)
    slots, shares = zip(*rows, strict=True)
    return np.array(slots), np.array(shares, dtype=float)


def active_robots_figure(store: Store, labels: list[str], path: Path) -> Path:
    """The share of active robots over time: 0 is an extinct swarm (mEDEA robots that
    heard nobody stop and listen)."""
    palette = store_colours(store, labels)
    fig, ax = plt.subplots(figsize=(9, 3.5))
    for label in labels:
        slots, shares = active_share(store, label)
        ax.plot(slots, shares, color=palette[label], label=label, lw=1.2)
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("slot")
    ax.set_ylabel("active robots (share)")
    ax.legend()
    return _save(fig, path)


def all_figures(
    store: Store,
    folder: Path,
    *,
    on_skip: Callable[[str, str], None] | None = None,
    curves: dict | None = None,
) -> list[Path]:
    """Every figure the database allows; `on_skip(figure, why)` hears of each one left out
    (validation figures before a validation, dynamics of mEDEA, which has no champion);
    `curves`: the experiment's learning curves when already read (not read again)."""
    from embevo.experiment.provenance import experiment_arena
    from embevo.experiment.runner import brain
    from embevo.experiment.validate import current_validation_rows
    from embevo.sim import get_robot

    def skip(name: str, why: str) -> None:
        if on_skip is not None:
            on_skip(name, why)

    config = store.config()
    labels = list(config.algorithms)
    palette = colours(labels, compared_or_reason(config)[0])
    folder.mkdir(parents=True, exist_ok=True)
    made: list[Path | None] = []
    for label in labels:
        name = f"dynamics-{label}.png"
        if config.algorithms[label]["type"] == "medea":
            skip(name, "mEDEA has no champion nor re-evaluations: see active-robots.png")
            continue
        made.append(dynamics_figure(store, label, folder / name, colour=palette[label]))
        if made[-1] is None:
            skip(name, f"no slot of {label} has run yet")
    from embevo.analysis.learning_curves import experiment_figure

    made.append(experiment_figure(store, folder, curves))
    if made[-1] is None:
        skip("learning-curves.png", "no slot of an algorithm with a champion has run yet")
    if config["robots"] > 1:
        made += [lineage_figure(store, label, folder / f"lineages-{label}.png") for label in labels]
        made.append(mean_champion_figure(store, labels, folder / "mean-champion-fitness.png"))
        made.append(active_robots_figure(store, labels, folder / "active-robots.png"))
    made.append(validation_density_figure(store, labels, folder / "validation-density.png"))
    if made[-1] is None:
        skip("validation-density.png", "not validated yet (embevo validate DIR)")
    best = []
    for label in labels:
        validated = dict(current_validation_rows(store, label))
        # the paper's selection: the validated best K entries lead the hall of fame
        # (their ids in the hall's order; only the two drawn have their genome read)
        for entry_id in store.hall_of_fame_ids(label, top=len(validated)) if validated else []:
            if entry_id in validated:
                best.append((validated[entry_id], label, entry_id))
    best.sort(key=lambda t: -t[0])
    if not best:
        skip(
            "trajectories-best1.png, trajectories-best2.png",
            "not validated yet (embevo validate DIR)",
        )
    arena, robot = experiment_arena(store), get_robot(config["robot"])
    for rank, (value, label, entry_id) in enumerate(best[:2], start=1):
        title = f"best controller #{rank} ({label}, validation {value:.1f})"
        name = f"trajectories-best{rank}.png"
        try:
            made.append(
                trajectory_figure(
                    arena,
                    robot,
                    store.entry_genome(entry_id),
                    title,
                    folder / name,
                    steps=config["validation"]["steps"],
                    brain=brain(config),
                )
            )
        except EmbevoError as error:  # a fitness of the config's own, not allowed to run
            skip(name, str(error))
            break
    return [p for p in made if p is not None]
