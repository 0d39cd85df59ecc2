"""The Gymnasium environment, the pictures and the simulator's CLI commands."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import embevo.sim
from embevo.cli.main import main
from embevo.sim import load_arena
from embevo.sim.bench import PROFILE_PARTS
from embevo.sim.gym_env import MazeEnv
from embevo.sim.render import draw_arena, render_array, save_picture

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_env_passes_the_gymnasium_checker() -> None:
    env = gymnasium.make(
        "embevo/Maze-v0", render_mode="rgb_array", max_steps=50, sensor_noise=0.02,
        motor_noise=0.02, render_size=120,
    )  # fmt: skip
    check_env(env.unwrapped, skip_render_check=False)
    env.close()
    check_env(
        gymnasium.make("embevo/Maze-v0", arena="labyrinth", robot="epuck", start="3").unwrapped
    )


def test_env_is_registered_once_and_made_by_id() -> None:
    import importlib

    importlib.reload(embevo.sim)  # a second import does not register twice
    assert embevo.sim.GYM_ID == "embevo/Maze-v0" and "embevo/Maze-v0" in gymnasium.registry
    env = gymnasium.make("embevo/Maze-v0", start="4", max_steps=5, robot="thymio")
    obs, info = env.reset(seed=1)
    assert obs.dtype == np.float32 and obs.shape == (7,)
    assert info["pose"][:2] == pytest.approx([3.35, 1.0])
    rewards, truncated = [], False
    for _ in range(5):
        obs, reward, terminated, truncated, _ = env.step(np.array([1.0, 1.0], dtype=np.float32))
        rewards.append(reward)
        assert not terminated
    assert truncated and all(0.0 <= r <= 1.0 for r in rewards)
    env.close()


def test_env_reset_is_seeded_and_rgb_array_renders() -> None:
    env = MazeEnv(render_mode="rgb_array", render_size=200)
    a, info_a = env.reset(seed=5)
    b, info_b = env.reset(seed=5)
    c, info_c = env.reset(seed=6)
    assert np.array_equal(a, b) and np.array_equal(info_a["pose"], info_b["pose"])
    assert not np.array_equal(info_a["pose"], info_c["pose"]) and c.shape == a.shape
    env.step(env.action_space.sample())
    frame = env.render()
    assert frame.shape == (200, 200, 3) and frame.dtype == np.uint8 and frame.std() > 0


def test_pictures_draw_robots_rays_and_trajectories(tmp_path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    arena = load_arena("maze")
    path = save_picture(
        tmp_path / "sub" / "fig.png", arena, robots=arena.poses, rays=True,
        trajectories=[np.array([[0.3, 1.0], [0.3, 1.5], [0.6, 1.8]])], labels=["best"],
    )  # fmt: skip
    assert path.read_bytes()[:8] == PNG_MAGIC
    ax = draw_arena(load_arena("labyrinth"), robots=np.array([[0.225, 3.075, 0.0]]), rays=True)
    assert ax.get_title() == "labyrinth"
    empty = render_array(arena, size=120, poses=False)
    drawn = render_array(arena, size=120, poses=True)
    assert empty.shape == (120, 120, 3) and not np.array_equal(empty, drawn)


def test_cli_arenas_lists_the_shipped_arenas(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["arenas"]) == 0
    out = capsys.readouterr().out
    for name in ("maze", "open", "loop", "labyrinth"):
        assert name in out
    assert main(["arenas", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    maze = next(row for row in rows if row["name"] == "maze")
    assert maze["poses"] == ["1", "2", "3", "4", "5", "6"] and maze["walls"] >= 20


def test_cli_show_writes_a_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "maze.png"
    assert main(["show", "maze", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == PNG_MAGIC and "wrote" in capsys.readouterr().out
    assert main(["show", "labyrinth", "--out", str(tmp_path / "l.png"), "--rays"]) == 0


def test_cli_reports_a_bad_arena_file_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.txt"
    bad.write_text("cell = 0.5\n####\n#1x#\n####\n", encoding="utf-8")
    assert main(["show", str(bad), "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert (
        err.startswith("embevo show: error: ") and "line 3, column 3: unknown character 'x'" in err
    )
    assert main(["show", "nope", "--out", str(tmp_path / "x.png")]) == 2
    assert "unknown arena 'nope'" in capsys.readouterr().err


def test_cli_bench_json_has_the_specified_keys(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--json", "--sizes", "1,3", "--min-time", "0.01", "--repeats", "1"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert set(result) == {
        "slot.1",
        "slot.3",
        "step.1",
        "step.3",
        "conditions",
        "ns_per_robot_step",
        "floor_ns_per_robot_step",
        "vs_floor",
    }
    rates = {k: v for k, v in result.items() if k.startswith(("slot.", "step."))}
    assert all(v > 0 for v in rates.values())
    ns = result["ns_per_robot_step"]
    assert ns == {k: round(1e9 / v, 1) for k, v in rates.items()}
    floor = result["floor_ns_per_robot_step"]
    assert floor["scalar"] > 0 and 1.0 < floor["walls_per_step"] < 3.0  # the maze: about 1.4
    assert result["vs_floor"] == {k: round(v / floor["scalar"], 2) for k, v in ns.items()}
    cond = result["conditions"]
    for key in ("robots", "sensors", "walls", "threads", "cpu_count", "first_call_s"):
        assert key in cond
    assert cond["robots"] == [1, 3] and cond["sensors"] == 8 and cond["arena"] == "maze"
    assert main(["bench", "--sizes", "2", "--min-time", "0.01", "--repeats", "1", "--profile"]) == 0
    out = capsys.readouterr().out
    assert "robot-steps/s" in out and " ns " in out
    assert "where a step goes" in out and "rays" in out and "collision" in out
    # the profile names every part of a step, each timed (`other`: the whole less the parts)
    line = next(text for text in out.splitlines() if text.startswith("where a step goes"))
    parts = dict(item.rsplit(" ", 1) for item in line.split(": ", 1)[1].split(", "))
    assert set(parts) == {"whole_step", "other", *PROFILE_PARTS}
    assert all(float(parts[p]) > 0 for p in ("whole_step", *PROFILE_PARTS))
