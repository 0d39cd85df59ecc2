"""`embevo replay`: the frames are the simulator's trajectory, written as GIF, MP4 or a page."""

import shutil
import subprocess

import numpy as np
import pytest
from PIL import Image

from embevo.analysis import replay as output
from embevo.cli.main import main
from embevo.experiment import seeding
from embevo.experiment.config import validate
from embevo.experiment.replay import champion_at, choose, parse_start, replay_of
from embevo.experiment.runner import arena_and_robot, execute, new_experiment
from embevo.experiment.store import Store
from embevo.experiment.validate import validate_experiment
from embevo.sim import BatchWorld

SMALL = {
    "name": "replays",
    "seed": 8,
    "runs": 2,
    "slots": 30,
    "recovery_steps": 3,
    "evaluation_steps": 6,
    "sensor_noise": 0.05,
    "motor_noise": 0.05,
    "validation": {"top": 5, "steps": 25},
    "algorithms": {
        "online": {"type": "online"},
        "restart": {"type": "restart", "restart_after": 2},
    },
}


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    folder = tmp_path_factory.mktemp("replay") / "x"
    with new_experiment(folder, validate(SMALL)) as store:
        execute(store)
        validate_experiment(store)
    return folder


@pytest.fixture(scope="module")
def swarm(tmp_path_factory):
    folder = tmp_path_factory.mktemp("replay") / "s"
    config = {
        **SMALL, "arena": "field", "robots": 4, "runs": 1, "slots": 12,
        "algorithms": {"islands": {"type": "restart", "exchange": "island", "migration_every": 3}},
    }  # fmt: skip
    with new_experiment(folder, validate(config)) as store:
        execute(store)
    return folder


def test_from_a_reference_pose_the_replay_is_the_validation(experiment):
    with Store(experiment) as store:
        choice = choose(store, best=1)
        entry = choice.entries[0]
        stored = dict(
            store.db.execute(
                "SELECT pose, fitness FROM validation WHERE entry_id = ?", (entry["entry_id"],)
            ).fetchall()
        )
        config = store.config()
        arena, robot = arena_and_robot(config["arena"], config["robot"])
        for index, name in enumerate(arena.pose_names[:3]):
            replay = replay_of(store, choice, pose=name)
            assert replay.poses.shape == (1, 26, 3)
            assert replay.fitness[0, -1] == stored[name]  # the very same number
            # and the trajectory is the one a whole validation slot runs, bit for bit
            world = BatchWorld(
                arena, robot, 1, sensor_noise=0.05, motor_noise=0.05,
                noise_seeds=[seeding.run_sequence(8, seeding.VALIDATION_STREAM, choice.label,
                                                  entry["entry_id"], index)],
            )  # fmt: skip
            p = arena.poses[index]
            world.reset(np.array([[p.x, p.y, p.heading]]))
            fitness, trajectory = world.run_slot(
                np.array([entry["genome"]]), 0, 25, trajectory=True
            )
            np.testing.assert_array_equal(replay.poses, trajectory)
            assert np.all(np.diff(replay.fitness[0]) >= 0)  # the fitness so far only grows


def test_the_best_is_ranked_by_validation_and_a_run_by_its_crowning(experiment):
    with Store(experiment) as store:
        means = [
            (v, e, label) for label in ("online", "restart") for e, v in store.validation(label)
        ]
        means.sort(key=lambda t: (-t[0], t[1]))
        assert [choose(store, best=k).entries[0]["entry_id"] for k in (1, 2, 3)] == [
            e for _, e, _ in means[:3]
        ]
        for run_id in (1, 3):
            events = store.db.execute(
                "SELECT slot, event FROM slots WHERE run_id = ? ORDER BY slot", (run_id,)
            ).fetchall()
            for slot in (0, 7, 29):
                crowned = max(s for s, e in events if s <= slot and e in ("initial", "adopted"))
                entry = champion_at(store, run_id, slot)
                assert (entry["run_id"], entry["adopted_at"]) == (run_id, crowned)
        assert champion_at(store, 1, None) == champion_at(store, 1, 29)


def test_a_swarm_replays_every_robot_in_one_arena(swarm):
    with Store(swarm) as store:
        choice = choose(store, run=2, slot=6)
        replay = replay_of(store, choice, steps=40)
        starts = [(r["start_x"], r["start_y"], r["start_heading"]) for r in store.runs()]
    assert replay.poses.shape == (4, 41, 3) and replay.names == [f"robot {k}" for k in range(4)]
    np.testing.assert_allclose(replay.poses[:, 0], starts)
    radius = replay.robot.radius
    for k in range(41):  # robots sharing the arena never overlap
        gaps = np.linalg.norm(replay.poses[:, None, k, :2] - replay.poses[None, :, k, :2], axis=-1)
        assert (gaps + np.eye(4) * 9).min() >= 2 * radius - 1e-6


def test_gif_and_mp4_hold_a_frame_per_step(experiment, tmp_path):
    with Store(experiment) as store:
        replay = replay_of(store, choose(store, entry=1), steps=12)
    gif = output.write(replay, tmp_path / "r.gif")
    with Image.open(gif) as image:
        assert image.n_frames == 13
        image.seek(0)
        first = np.asarray(image.convert("RGB"))
        image.seek(12)
        last = np.asarray(image.convert("RGB"))
    assert first.shape == (output.SIZE, output.SIZE, 3) and (first != last).any()
    if shutil.which("ffprobe") is None:
        pytest.skip("ffmpeg is not installed (Debian: apt-get install ffmpeg)")
    mp4 = output.write(replay, tmp_path / "r.mp4")
    frames = subprocess.run(
        ["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0",
         "-show_entries", "stream=nb_read_frames", "-of", "csv=p=0", str(mp4)],
        capture_output=True, text=True, check=True,
    ).stdout.strip()  # fmt: skip
    assert frames == "13"


def test_without_ffmpeg_an_mp4_is_a_one_line_error(experiment, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(output.shutil, "which", lambda name: None)
    assert main(["replay", str(experiment), "--entry", "1", "--out", str(tmp_path / "r.mp4")]) == 2
    err = capsys.readouterr().err
    assert "needs ffmpeg (Debian: apt-get install ffmpeg)" in err and err.count("\n") == 1


def test_the_gym_env_frames_go_to_a_gif_in_one_call(tmp_path):
    from embevo.sim.gym_env import MazeEnv

    env = MazeEnv(render_mode="rgb_array", render_size=80, max_steps=6)
    path = output.record_env_gif(env, tmp_path / "env.gif", steps=10, seed=1)
    with Image.open(path) as image:
        assert image.n_frames == 7 and image.size == (80, 80)  # reset + 6 steps, truncated
    with pytest.raises(output.EmbevoError, match="render_mode='rgb_array'"):
        output.record_env_gif(MazeEnv(), tmp_path / "x.gif")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--entry", "1", "--start", "1,2"], "expected X,Y,HEADING"),
        (["--entry", "999"], "--entry 999: no such hall-of-fame entry"),
        (["--entry", "1", "--pose", "9"], "--pose 9: arena 'maze' has the poses 1, 2, 3"),
        (["--run", "1", "--slot", "30"], "--slot 30: run 1 has slots 0 to 29"),
        (["--run", "9"], "no run 9"),
        (["--entry", "1", "--start=-5,-5,0"], "is not free space in arena 'maze'"),
    ],
)
def test_bad_input_is_a_clear_error(experiment, tmp_path, capsys, args, message):
    assert main(["replay", str(experiment), *args, "--out", str(tmp_path / "r.html")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.startswith("embevo replay: error: ")


def test_replay_writes_what_the_suffix_names_and_refuses_others(experiment, tmp_path, capsys):
    assert main(["replay", str(experiment), "--entry", "1", "--out", str(tmp_path / "r.png")]) == 2
    assert "expected a .gif, .mp4 or .html file name" in capsys.readouterr().err
    out = tmp_path / "r.html"
    assert main(["replay", str(experiment), "--best", "1", "--start", "0.3,1.0,90",
                 "--steps", "5", "--out", str(out)]) == 0  # fmt: skip
    assert out.read_text().startswith("<!DOCTYPE html>")
    assert parse_start("0.3,1.0,90") == pytest.approx((0.3, 1.0, np.pi / 2))


def test_another_arena_starts_from_its_poses(experiment):
    with Store(experiment) as store:
        replay = replay_of(store, choose(store, entry=2), arena_name="loop", pose=None, steps=8)
    first = replay.arena.poses[0]
    assert replay.arena.name == "loop" and "loop" in replay.title
    np.testing.assert_allclose(replay.poses[0, 0], [first.x, first.y, first.heading])


def test_an_unwritable_out_is_a_clear_error(experiment, tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    out = blocker / "r.html"  # a folder that is a file
    assert main(["replay", str(experiment), "--entry", "1", "--out", str(out)]) == 2
    assert f"--out {out}: cannot write it" in capsys.readouterr().err
