"""The paper's figures, from an experiment's database (matplotlib, Agg, PNG files).

- `dynamics_figure`: Fig. 4/5, one run's evolution: champion fitness over slots on top,
  the champion's re-evaluation count drawn downward below, a tick at each new champion.
- `validation_density_figure`: Fig. 6, the density of the validation fitness of the
  validated hall-of-fame entries of each algorithm, on one plot.
- `trajectory_figure`: Fig. 8/9, a controller's trajectories from the reference poses.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from embevo.analysis.reigns import longest_reign_run  # noqa: E402
from embevo.experiment.store import Store  # noqa: E402

COLOURS = {"online": "tab:blue", "restart": "tab:red"}


def _colour(label: str, index: int) -> str:
    return COLOURS.get(label, f"C{index + 2}")


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def dynamics_figure(store: Store, label: str, path: Path) -> Path | None:
    found = longest_reign_run(store, label)
    if found is None:
        return None
    _, run_id, rows = found
    slots = np.array([r[1] for r in rows])
    champion = np.array([np.nan if r[5] is None else r[5] for r in rows])
    reevaluations = np.array([r[7] for r in rows])
    new = slots[[r[4] in ("initial", "adopted") for r in rows]]
    fig, (top, bottom) = plt.subplots(
        2, 1, sharex=True, figsize=(9, 5), gridspec_kw={"height_ratios": [2, 1]}
    )
    top.step(slots, champion, where="post", color=_colour(label, 0), lw=1)
    top.plot(
        new,
        np.full(len(new), np.nanmax(champion) * 1.05 if len(champion) else 1),
        "|",
        color="k",
        ms=6,
    )
    top.set_ylabel("champion fitness")
    top.set_title(f"{label}: run {run_id} (the longest champion reign); ticks: new champions")
    bottom.bar(slots, -reevaluations, width=1.0, color="0.4")
    bottom.set_ylabel("re-evaluations")
    bottom.set_xlabel("evaluation slot")
    bottom.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{-v:.0f}"))
    return _save(fig, path)


def validation_density_figure(store: Store, labels: list[str], path: Path) -> Path | None:
    from scipy.stats import gaussian_kde

    fig, ax = plt.subplots(figsize=(7, 4))
    drawn = False
    for i, label in enumerate(labels):
        values = np.array([v for _, v in store.validation(label)])
        if len(values) < 2:
            continue
        drawn = True
        grid = np.linspace(values.min(), values.max(), 200)
        if np.ptp(values) > 0:
            ax.plot(
                grid,
                gaussian_kde(values)(grid),
                color=_colour(label, i),
                label=f"{label} (n={len(values)})",
            )
        ax.hist(values, bins=30, density=True, alpha=0.25, color=_colour(label, i))
    if not drawn:
        plt.close(fig)
        return None
    ax.set_xlabel("validation fitness (mean over the reference poses)")
    ax.set_ylabel("density")
    ax.legend()
    return _save(fig, path)


def trajectory_figure(
    arena, robot, genome: list[float], title: str, path: Path, *, steps: int
) -> Path:
    from embevo.sim import BatchWorld

    poses = np.array([[p.x, p.y, p.heading] for p in arena.poses], dtype=np.float64)
    world = BatchWorld(arena, robot, len(poses))
    world.reset(poses)
    genomes = np.repeat(np.asarray(genome, dtype=np.float64)[None, :], len(poses), axis=0)
    fitness, trajectory = world.run_slot(genomes, 0, steps, trajectory=True)
    fig, ax = plt.subplots(figsize=(6, 6))
    for x0, y0, x1, y1 in arena.walls:
        ax.plot([x0, x1], [y0, y1], color="k", lw=2)
    for k, name in enumerate(arena.pose_names):
        ax.plot(
            trajectory[k, :, 0], trajectory[k, :, 1], lw=1.2, label=f"pose {name}: {fitness[k]:.1f}"
        )
        ax.plot(trajectory[k, 0, 0], trajectory[k, 0, 1], "o", color="k", ms=4)
        ax.annotate(
            name, trajectory[k, 0, :2], textcoords="offset points", xytext=(3, 3), fontsize=8
        )
    ax.set_aspect("equal")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper right")
    return _save(fig, path)


def lineage_figure(store: Store, label: str, path: Path) -> Path | None:
    """How lineages spread in the first swarm of `label`: the share of its robots running a
    genome of each lineage (the robot where that ancestry began), slot by slot."""
    robots = [r for r in store.runs() if r["algorithm"] == label and r["swarm"] == 0]
    if not robots:
        return None
    series = [store.lineage_rows(r["run_id"]) for r in robots]
    slots = np.array([slot for slot, _ in series[0]])
    origins = np.array([[origin for _, origin in rows] for rows in series])  # robots x slots
    n = len(robots)
    shares = np.array(
        [(origins == k).mean(axis=0) for k in range(n)] + [(origins < 0).mean(axis=0)]
    )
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
    """The mean champion fitness over the robots (and runs) of each algorithm, slot by slot."""
    fig, ax = plt.subplots(figsize=(9, 4))
    for i, label in enumerate(labels):
        rows = store.db.execute(
            "SELECT s.slot, AVG(COALESCE(s.champion_fitness, 0)) FROM slots s JOIN runs r USING (run_id)"
            " WHERE r.algorithm = ? GROUP BY s.slot ORDER BY s.slot",
            (label,),
        ).fetchall()
        if rows:
            slots, means = zip(*rows, strict=True)
            ax.plot(slots, means, color=_colour(label, i), label=label, lw=1.2)
    ax.set_xlabel("slot")
    ax.set_ylabel("mean champion fitness")
    ax.legend()
    return _save(fig, path)


def all_figures(store: Store, folder: Path) -> list[Path]:
    """Every figure the database allows (validation figures only once validated)."""
    from embevo.experiment.runner import arena_and_robot

    config = store.config()
    labels = list(config.algorithms)
    folder.mkdir(parents=True, exist_ok=True)
    made = [dynamics_figure(store, label, folder / f"dynamics-{label}.png") for label in labels]
    if config["robots"] > 1:
        made += [lineage_figure(store, label, folder / f"lineages-{label}.png") for label in labels]
    made.append(mean_champion_figure(store, labels, folder / "mean-champion-fitness.png"))
    made.append(validation_density_figure(store, labels, folder / "validation-density.png"))
    best = []
    for label in labels:
        validated = dict(store.validation(label))
        for entry in store.hall_of_fame(label):
            if entry["entry_id"] in validated:
                best.append((validated[entry["entry_id"]], label, entry))
    best.sort(key=lambda t: -t[0])
    arena, robot = arena_and_robot(config["arena"], config["robot"])
    for rank, (value, label, entry) in enumerate(best[:2], start=1):
        title = f"best controller #{rank} ({label}, validation {value:.1f})"
        made.append(
            trajectory_figure(
                arena,
                robot,
                entry["genome"],
                title,
                folder / f"trajectories-best{rank}.png",
                steps=config["validation"]["steps"],
            )
        )
    return [p for p in made if p is not None]
