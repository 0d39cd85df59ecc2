"""Runs: results independent of --jobs and of kill-and-resume; validation; export; reproduce.
(Runs on Ray: test_sweep.py, beside the sweep on the same Ray.)"""

import csv
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from run_helpers import results

from embevo.cli.main import main
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.store import Store

SMALL = {
    "name": "small",
    "seed": 5,
    "runs": 2,
    "slots": 24,
    "recovery_steps": 5,
    "evaluation_steps": 5,
    "checkpoint_every": 5,
    "validation": {"top": 6, "steps": 10},
    "algorithms": {
        "online": {"type": "online"},
        "restart": {"type": "restart", "restart_after": 2},
    },
}


def run_small(folder: Path, jobs: int, **changes) -> dict:
    config = validate({**SMALL, **changes})
    with new_experiment(folder, config) as store:
        execute(store, jobs=jobs)
    return results(folder)


def test_results_do_not_depend_on_jobs(tmp_path):
    one = run_small(tmp_path / "one", 1)
    two = run_small(tmp_path / "two", 2)
    assert one == two
    assert len(one["slots"]) == 4 * 24
    assert all(r[-2:] == (24, 1) for r in one["runs"])
    events = {row[4] for row in one["slots"]}
    assert {"initial", "reevaluated", "rejected"} <= events and "restart" in events


@pytest.mark.parametrize("noise", [0.0, 0.05])
def test_results_do_not_depend_on_checkpoint_spacing(tmp_path, noise):
    def run(name, every):
        return run_small(
            tmp_path / name, 1, checkpoint_every=every, sensor_noise=noise, motor_noise=noise
        )

    assert run("a", 5) == run("b", 7) == run("c", 24)


def test_noisy_runs_are_reproducible(tmp_path):
    a = run_small(tmp_path / "a", 1, sensor_noise=0.05, motor_noise=0.05)
    b = run_small(tmp_path / "b", 2, sensor_noise=0.05, motor_noise=0.05)
    clean = run_small(tmp_path / "c", 1)
    assert a == b and a["slots"] != clean["slots"]


def test_hall_of_fame_matches_the_slot_events(tmp_path):
    out = run_small(tmp_path / "x", 1)
    for run_id in {r[0] for r in out["slots"]}:
        rows = [r for r in out["slots"] if r[0] == run_id]
        crowned = [r[1] for r in rows if r[4] in ("initial", "adopted")]
        assert sorted(h[3] for h in out["hall"] if h[0] == run_id) == crowned


@pytest.mark.slow
def test_kill_and_resume_gives_the_uninterrupted_results(tmp_path):
    config = tmp_path / "long.toml"
    config.write_text(
        'name = "long"\nseed = 3\nruns = 6\nslots = 2000\nrecovery_steps = 30\nevaluation_steps = 30\n'
        'checkpoint_every = 4\n[algorithms.online]\ntype = "online"\n[algorithms.restart]\ntype = "restart"\n'
    )
    reference = tmp_path / "reference"
    assert main(["run", str(config), "--out", str(reference), "--quiet"]) == 0
    killed = tmp_path / "killed"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "embevo.cli.main",
            "run",
            str(config),
            "--out",
            str(killed),
            "--quiet",
        ]
    )
    deadline = time.time() + 60
    done = 0
    while time.time() < deadline:
        time.sleep(0.05)
        try:
            db = sqlite3.connect(killed / "results.sqlite", timeout=5)
            done = db.execute("SELECT SUM(slots_done) FROM runs").fetchone()[0] or 0
            db.close()
        except sqlite3.Error:
            continue
        if done >= 400:  # the first commit (4096 rows at most), far from the end (12 x 2000)
            break
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    partial = results(killed)
    assert 0 < sum(r[6] for r in partial["runs"]) < 12 * 2000, "the kill should land mid-run"
    assert main(["run", "--resume", str(killed), "--quiet"]) == 0
    assert results(killed) == results(reference)


def test_validation_is_the_mean_over_the_reference_poses(tmp_path):
    from embevo.sim import BatchWorld, get_robot, load_arena

    folder = tmp_path / "v"
    run_small(folder, 1)
    assert main(["validate", str(folder), "--top", "3"]) == 0
    with Store(folder) as store:
        best = store.hall_of_fame("restart")[:3]
        validated = dict(store.validation("restart"))
        assert sorted(validated) == sorted(e["entry_id"] for e in best)
        arena, robot = load_arena("maze"), get_robot("paper-sim")
        entry = best[0]
        by_hand = []
        for pose in arena.poses:
            world = BatchWorld(arena, robot, 1)
            world.reset(np.array([[pose.x, pose.y, pose.heading]]))
            by_hand.append(world.run_slot(np.array([entry["genome"]]), 0, 10)[0])
        assert validated[entry["entry_id"]] == pytest.approx(np.mean(by_hand), rel=1e-12)


def test_export_csv(tmp_path):
    folder = tmp_path / "e"
    run_small(folder, 1)
    assert main(["export", str(folder), "--format", "csv"]) == 0
    with open(folder / "export" / "slots.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4 * 24 and set(rows[0]) >= {
        "run_id",
        "slot",
        "kind",
        "fitness",
        "event",
        "sigma",
    }


def test_export_parquet(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    folder = tmp_path / "p"
    run_small(folder, 1)
    assert main(["export", str(folder), "--format", "parquet"]) == 0
    table = pq.read_table(folder / "export" / "hall_of_fame.parquet")
    with Store(folder) as store:
        assert table.num_rows == len(store.hall_of_fame("online")) + len(
            store.hall_of_fame("restart")
        )
    assert {"run_id", "score", "genome"} <= set(table.column_names)


def test_a_bad_arena_is_refused_before_anything_is_written(tmp_path, capsys):
    config = tmp_path / "c.toml"
    config.write_text('arena = "atlantis"\n[algorithms.a]\ntype = "restart"\n')
    assert main(["run", str(config), "--out", str(tmp_path / "out")]) == 2
    assert "unknown arena 'atlantis'" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_database_without_an_experiment_is_a_clear_error(tmp_path, capsys):
    sqlite3.connect(tmp_path / "results.sqlite").execute("CREATE TABLE other (x)")
    assert main(["report", str(tmp_path)]) == 2
    assert "holds no experiment config" in capsys.readouterr().err
    (tmp_path / "results.sqlite").write_text("not a database")
    assert main(["run", "--resume", str(tmp_path)]) == 2
    assert "not a readable embevo database" in capsys.readouterr().err


def test_bad_folder_is_a_clear_error(tmp_path, capsys):
    assert main(["validate", str(tmp_path / "nothing")]) == 2
    assert "no experiment here" in capsys.readouterr().err


def _cpu_seconds() -> float:
    """User + system CPU time of this process and of its ended children."""
    import resource

    own, children = (
        resource.getrusage(who) for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)
    )
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def test_reproduce_quick_writes_the_report(tmp_path):
    out = tmp_path / "r"
    before = _cpu_seconds()
    assert main(["reproduce", "--quick", "--out", str(out)]) == 0
    # The goal is < 20 s wall on 2 cores (benchmarks/reproduce_time.py measures it); on a
    # shared machine the wall time says more about the others' load, so the test bounds the
    # CPU time this process and its workers spent instead, which the load hardly changes.
    assert _cpu_seconds() - before < 20
    report = json.loads((out / "report.json").read_text())
    for label in ("online", "restart"):
        algo = report["algorithms"][label]
        assert algo["hall_of_fame_size"] > 0
        assert (
            set(algo["validation"]) == {"median", "q1", "q3", "n"} and algo["validation"]["n"] > 0
        )
        assert set(algo["longest_reign"]) >= {"slots", "reevaluations"}
    assert report["algorithms"]["restart"]["longest_reign"]["reevaluations"] <= 7
    assert {"hall_of_fame_ratio", "mann_whitney_p", "wall_seconds", "protocol"} <= set(report)
    md = (out / "report.md").read_text()
    assert "| hall-of-fame size |" in md
    # the task, its fitness and its range (docs/tasks.md): the paper's, 60 and 120 steps
    assert report["task"]["name"] == "avoid"
    assert report["task"]["slot_range"] == [0.0, 60.0]
    assert report["task"]["validation_range"] == [0.0, 120.0]
    assert "Task: `avoid`; fitness: obstacle avoidance" in md
    assert "a validation fitness in [0, 120] over 120 steps" in md
    for name in ("dynamics-online", "dynamics-restart", "validation-density", "trajectories-best1"):
        assert (out / f"{name}.png").stat().st_size > 1000
