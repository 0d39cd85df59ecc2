"""Pictures of arenas, robots, sensor rays and trajectories (matplotlib, Agg when saving).

:func:`draw_arena` draws onto an Axes (for composing figures such as the paper's Fig. 8/9);
:func:`save_picture` writes a PNG; :func:`render_array` gives an RGB array (Gymnasium).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from embevo.sim.arena import Arena, Pose
from embevo.sim.geometry import ray_distances
from embevo.sim.robot import RobotSpec, get_robot

WALL_COLOR = "#222222"
POSE_COLOR = "#1f77b4"
ROBOT_COLOR = "#d62728"
RAY_COLOR = "#ff7f0e"


def _as_poses(robots: np.ndarray | Sequence[Pose] | None) -> np.ndarray:
    if robots is None:
        return np.zeros((0, 3))
    return np.asarray(robots, dtype=np.float64).reshape(-1, 3)


def ray_segments(
    arena: Arena, robot: RobotSpec | str, poses: np.ndarray, shared: bool = False
) -> np.ndarray:
    """Each sensor ray from the body's edge to what it hits (or to its full range when it
    hits nothing): ``(n, S, 2, 2)`` start and end points, as the simulator senses them
    (other robots count when ``shared``)."""
    spec = get_robot(robot)
    bodies = _as_poses(poses)
    dist = ray_distances(arena, spec, bodies, shared=shared)  # (n, S), from the centre
    angles = bodies[:, 2:3] + np.asarray(spec.sensor_angles)[None, :]
    unit = np.stack([np.cos(angles), np.sin(angles)], axis=-1)  # (n, S, 2)
    centre = bodies[:, None, :2]
    return np.stack([centre + spec.radius * unit, centre + dist[..., None] * unit], axis=2)


def draw_arena(
    arena: Arena,
    ax: Any = None,
    poses: bool = True,
    robots: np.ndarray | Sequence[Pose] | None = None,
    rays: bool = False,
    trajectories: np.ndarray | Sequence[np.ndarray] | None = None,
    robot: RobotSpec | str = "paper-sim",
    shared: bool = False,
    title: str | None = None,
    labels: Sequence[str] | None = None,
) -> Any:
    """Draw the arena's walls and obstacles, and optionally its start poses, robots and paths.

    ``robots``: poses ``(n, 3)`` (or Poses) drawn as discs of ``robot``'s radius with a heading
    tick; ``rays=True`` adds each sensor ray up to what it hits (other robots count when
    ``shared``). ``trajectories``: ``(n, T, >=2)`` array or a list of ``(T, >=2)`` paths, each
    drawn as a line with a dot at its start; ``labels`` names them in a legend.
    Returns the Axes.
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Circle

    spec = get_robot(robot)
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 6))
    walls = arena.walls
    ax.add_collection(
        LineCollection(walls.reshape(-1, 2, 2), colors=WALL_COLOR, linewidths=2.0, zorder=2)
    )
    for x, y, r in arena.obstacles:
        ax.add_patch(Circle((x, y), r, facecolor="#888888", edgecolor=WALL_COLOR, zorder=2))
    if arena.solid_mask is not None:
        xmin, _, xmax, ymax = arena.bounds
        ymin = ymax - arena.solid_mask.shape[0] * arena.cell
        ax.imshow(
            arena.solid_mask,
            extent=(xmin, xmax, ymin, ymax),
            cmap="Greys",
            vmin=0,
            vmax=2.5,
            interpolation="nearest",
            zorder=1,
        )
    if poses:
        for name, pose in zip(arena.pose_names, arena.poses, strict=True):
            ax.plot(pose.x, pose.y, "o", color=POSE_COLOR, markersize=5, zorder=4)
            ax.annotate(
                "",
                xy=(pose.x + 0.12 * np.cos(pose.heading), pose.y + 0.12 * np.sin(pose.heading)),
                xytext=(pose.x, pose.y),
                arrowprops={"arrowstyle": "->", "color": POSE_COLOR},
                zorder=4,
            )
            ax.text(pose.x + 0.04, pose.y + 0.04, name, color=POSE_COLOR, fontsize=11,
                    fontweight="bold", zorder=5)  # fmt: skip
    if trajectories is not None:
        paths = [np.asarray(t, dtype=np.float64) for t in trajectories]
        colors = plt.get_cmap("tab10")
        for k, path in enumerate(paths):
            label = labels[k] if labels is not None and k < len(labels) else None
            ax.plot(path[:, 0], path[:, 1], "-", color=colors(k % 10), linewidth=1.2,
                    label=label, zorder=3)  # fmt: skip
            ax.plot(path[0, 0], path[0, 1], "o", color=colors(k % 10), markersize=4, zorder=3)
        if labels is not None:
            ax.legend(loc="best", fontsize=8)
    bodies = _as_poses(robots)
    if bodies.shape[0]:
        if rays:
            segments = ray_segments(arena, spec, bodies, shared=shared)
            ax.add_collection(
                LineCollection(
                    segments.reshape(-1, 2, 2), colors=RAY_COLOR, linewidths=0.8, zorder=5
                )
            )
        for x, y, heading in bodies:
            ax.add_patch(
                Circle((x, y), spec.radius, facecolor="none", edgecolor=ROBOT_COLOR, zorder=6)
            )
            ax.plot([x, x + spec.radius * np.cos(heading)], [y, y + spec.radius * np.sin(heading)],
                    color=ROBOT_COLOR, linewidth=1.2, zorder=6)  # fmt: skip
    xmin, ymin, xmax, ymax = arena.bounds
    pad = 0.03 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title if title is not None else arena.name)
    return ax


def save_picture(path: str | Path, arena: Arena, dpi: int = 120, **kwargs: Any) -> Path:
    """Draw ``arena`` (with :func:`draw_arena`'s keyword options) into a PNG at ``path``."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(6, 6))
    ax = figure.add_subplot()
    draw_arena(arena, ax=ax, **kwargs)
    figure.tight_layout()
    target = Path(path)
    if target.parent and not target.parent.exists():
        target.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(target, dpi=dpi)
    return target


def render_array(arena: Arena, size: int = 400, **kwargs: Any) -> np.ndarray:
    """The picture as an RGB ``uint8`` array ``(size, size, 3)`` (off-screen, Agg)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    dpi = 100
    figure = Figure(figsize=(size / dpi, size / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(figure)
    ax = figure.add_axes((0.0, 0.0, 1.0, 1.0))
    draw_arena(arena, ax=ax, **kwargs)
    ax.set_axis_off()
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    return np.ascontiguousarray(rgba[..., :3])
