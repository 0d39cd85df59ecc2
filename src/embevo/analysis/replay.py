"""A replay written for a person to watch: an animated GIF (Pillow), an MP4 (ffmpeg) or one
self-contained HTML page (a canvas, its data and its script inline: nothing is loaded
from the network) with play, pause, scrub and speed controls.

Every frame shows the arena, each robot with its sensor rays ending where they hit, its
trail so far and its fitness so far. `write_gif` also writes any list of RGB frames, such
as those of the Gymnasium env's ``render()`` (`record_env_gif` runs an episode and does).
"""

from __future__ import annotations

import json
import shutil
import subprocess
from collections.abc import Callable, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from embevo.errors import EmbevoError
from embevo.experiment.replay import Replay

FORMATS = (".gif", ".mp4", ".html")
MAX_VIDEO_FRAMES = 1500  # a longer replay shows every k-th step in a GIF or MP4
SIZE = 560  # pixels of a GIF or MP4 frame (and the page's canvas), square


def write(replay: Replay, path: str | Path) -> Path:
    """Write `replay` to `path`, in the format its suffix names."""
    try:
        return _write(replay, Path(path))
    except OSError as error:
        raise EmbevoError(f"--out {path}: cannot write it ({error.strerror or error})") from None


def _write(replay: Replay, target: Path) -> Path:
    suffix = target.suffix.lower()
    if suffix not in FORMATS:
        raise EmbevoError(f"--out {target}: expected a .gif, .mp4 or .html file name")
    if target.is_dir():
        raise EmbevoError(f"--out {target}: is a folder, expected a {suffix} file name")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise EmbevoError(
            f"--out {target}: an MP4 needs ffmpeg (Debian: apt-get install ffmpeg); .gif and .html need nothing"
        )
    target.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".html":
        target.write_text(html_page(replay))
        return target
    stride = -(-replay.poses.shape[1] // MAX_VIDEO_FRAMES)
    frames = list(_shown(frames_of(replay, stride=stride), -(-replay.poses.shape[1] // stride)))
    fps = 1.0 / (replay.dt * stride)  # real time
    if suffix == ".gif":
        return write_gif(frames, target, fps=fps)
    return _write_mp4(frames, target, fps)


# -- frames -----------------------------------------------------------------------------


def _shown(frames: Any, total: int) -> Any:
    """`frames`, with a progress bar on a terminal (drawing takes about 25 ms a frame)."""
    import sys

    if not sys.stderr.isatty() or total < 100:
        return frames
    from rich.console import Console
    from rich.progress import track

    return track(frames, total=total, description="drawing frames", console=Console(stderr=True))


def _colours(n: int) -> list[str]:
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("tab10")
    return [matplotlib_hex(cmap(k % 10)) for k in range(n)]


def matplotlib_hex(rgba: tuple) -> str:
    from matplotlib.colors import to_hex

    return to_hex(rgba)


def frames_of(replay: Replay, *, stride: int = 1, size: int = SIZE) -> Any:
    """The replay's frames as RGB arrays (size, size, 3), every `stride`-th step: the
    arena drawn once, the robots, rays, trails and the fitness text updated per frame."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    from embevo.sim.render import RAY_COLOR, draw_arena

    figure = Figure(figsize=(size / 100, size / 100), dpi=100)
    canvas = FigureCanvasAgg(figure)
    ax = figure.add_axes((0.0, 0.0, 1.0, 0.93))
    draw_arena(replay.arena, ax=ax, poses=False, robot=replay.robot, title="")
    ax.set_axis_off()
    text = figure.text(0.01, 0.99, "", va="top", fontsize=7, family="monospace")
    colours = _colours(len(replay.names))
    radius = replay.robot.radius
    n, total = replay.poses.shape[:2]
    rays = LineCollection([], colors=RAY_COLOR, linewidths=0.8, zorder=5)
    ax.add_collection(rays)
    trails = [ax.plot([], [], "-", color=c, lw=1.0, zorder=3)[0] for c in colours]
    bodies = [
        ax.add_patch(Circle((0, 0), radius, facecolor=c, alpha=0.6, edgecolor="k", zorder=6))
        for c in colours
    ]
    heads = [ax.plot([], [], "-", color="k", lw=1.2, zorder=7)[0] for _ in colours]
    for k in range(0, total, stride):
        rays.set_segments(replay.rays[:, k].reshape(-1, 2, 2))
        for i in range(n):
            x, y, heading = replay.poses[i, k]
            trails[i].set_data(replay.poses[i, : k + 1, 0], replay.poses[i, : k + 1, 1])
            bodies[i].center = (x, y)
            heads[i].set_data([x, x + radius * np.cos(heading)], [y, y + radius * np.sin(heading)])
        text.set_text(f"{replay.title}\n{status_line(replay, k)}")
        canvas.draw()
        yield np.ascontiguousarray(np.asarray(canvas.buffer_rgba())[..., :3])


def status_line(replay: Replay, k: int) -> str:
    """ "step k of T, t = ... s; fitness so far ..." for frame k."""
    total = replay.poses.shape[1] - 1
    fit = replay.fitness[:, k]
    most = f" of at most {k * replay.max_fitness:g}" if replay.max_fitness is not None else ""
    if len(fit) == 1:
        shown = f"fitness so far {fit[0]:.2f}{most}"
    else:
        shown = f"fitness so far: mean {fit.mean():.2f}, best {fit.max():.2f}{most}"
    return f"step {k} of {total} (t = {k * replay.dt:.1f} s); {shown}"


def write_gif(frames: Sequence[np.ndarray], path: str | Path, *, fps: float = 10.0) -> Path:
    """Write RGB frames ((H, W, 3) uint8 arrays, e.g. the Gymnasium env's ``render()``)
    as an animated GIF that loops."""
    from PIL import Image

    frames = list(frames)
    if not frames:
        raise EmbevoError(f"{path}: no frames to write")
    if not fps > 0:
        raise EmbevoError(f"fps: expected a number > 0, got {fps!r}")
    images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
    target = Path(path)
    images[0].save(
        target,
        save_all=True,
        append_images=images[1:],
        duration=max(20, round(1000 / fps)),  # ms a frame (browsers show at most 50 a second)
        loop=0,
    )
    return target


def record_env_gif(
    env: Any,
    path: str | Path,
    *,
    steps: int = 200,
    policy: Callable[[np.ndarray], np.ndarray] | None = None,
    seed: int | None = None,
) -> Path:
    """Run one episode of a Gymnasium env made with ``render_mode="rgb_array"`` (at most
    `steps` steps; `policy(observation)` gives the action, default random actions) and
    write its frames as a GIF at the env's ``render_fps``."""
    if getattr(env, "render_mode", None) != "rgb_array":
        raise EmbevoError("record_env_gif: make the env with render_mode='rgb_array'")
    observation, _ = env.reset(seed=seed)
    frames = [env.render()]
    for _ in range(steps):
        action = env.action_space.sample() if policy is None else policy(observation)
        observation, _, terminated, truncated, _ = env.step(action)
        frames.append(env.render())
        if terminated or truncated:
            break
    fps = env.metadata.get("render_fps", 10)
    return write_gif(frames, path, fps=fps)


def _write_mp4(frames: list[np.ndarray], path: Path, fps: float) -> Path:
    height, width = frames[0].shape[:2]
    command = [
        "ffmpeg", "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
        "-s", f"{width}x{height}", "-r", f"{fps:g}", "-i", "-",
        "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", str(path),
    ]  # fmt: skip
    result = subprocess.run(
        command, input=b"".join(f.tobytes() for f in frames), capture_output=True, check=False
    )
    if result.returncode != 0:
        message = result.stderr.decode(errors="replace").strip().splitlines()
        raise EmbevoError(
            f"--out {path}: ffmpeg failed ({message[-1] if message else result.returncode})"
        )
    return path


# -- the page -----------------------------------------------------------------------------


def page_data(replay: Replay) -> dict[str, Any]:
    """What the page draws, as plain JSON: metres and radians, one entry per frame."""
    arena = replay.arena
    return {
        "title": replay.title,
        "bounds": [float(v) for v in arena.bounds],
        "walls": np.round(arena.walls, 6).tolist(),
        "discs": np.round(arena.obstacles, 6).tolist(),
        "radius": float(replay.robot.radius),
        "dt": replay.dt,
        "max_fitness": replay.max_fitness,
        "names": replay.names,
        "colours": _colours(len(replay.names)),
        "poses": replay.poses.tolist(),  # full precision: the page draws the simulator's poses
        "fitness": np.round(replay.fitness, 6).tolist(),
        # each ray as its length from the centre to its hit (the page draws it from the
        # body's edge), at the robot's heading plus the sensor's angle
        "sensor_angles": [float(a) for a in replay.robot.sensor_angles],
        "ray_lengths": np.round(ray_lengths(replay), 6).tolist(),
    }


def ray_lengths(replay: Replay) -> np.ndarray:
    """(robots, frames, sensors): each ray's length from the robot's centre to its hit."""
    return np.linalg.norm(replay.rays[..., 1, :] - replay.poses[:, :, None, :2], axis=-1)


def html_page(replay: Replay) -> str:
    """One self-contained page: the template with the replay's data inline."""
    template = resources.files("embevo.analysis").joinpath("replay_page.html").read_text()
    data = json.dumps(page_data(replay), separators=(",", ":"))
    # "</" cannot end the inline script early: JSON allows "<\/" for "</"
    return template.replace("__REPLAY_DATA__", data.replace("</", "<\\/")).replace(
        "__SIZE__", str(SIZE)
    )
