"""Sweeps and reproduce over seeds: the same whatever --jobs, the backend or a kill -9 and
resume; bad grids refused before anything is written; reports rebuilt from the folder. Runs
and sweeps on one local Ray give the local results."""

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from run_helpers import reproduce_report
from test_integrity import alive, descendants, wait_for
from test_runs import SMALL, results, run_small

from embevo.cli.main import main
from embevo.experiment import sweep as sets
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment

TINY = """name = "tiny"
seed = 5
runs = 2
slots = 24
recovery_steps = 5
evaluation_steps = 5
checkpoint_every = 5
[validation]
top = 6
steps = 10
[algorithms.online]
type = "online"
[algorithms.restart]
type = "restart"
restart_after = 2
"""
GRID = ["--grid", "sensor_noise=0,0.05", "--grid", "algorithms.restart.restart_after=2,4"]


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def databases(folder: Path) -> dict:
    """Every experiment's slots and hall of fame, by its folder within the sweep."""
    out = {}
    for db_path in sorted(folder.rglob("results.sqlite")):
        db = sqlite3.connect(db_path)
        out[str(db_path.parent.relative_to(folder))] = (
            db.execute("SELECT * FROM slots ORDER BY run_id, slot").fetchall(),
            db.execute(
                "SELECT run_id, score, adopted_at, genome FROM hall_of_fame ORDER BY entry_id"
            ).fetchall(),
            db.execute("SELECT * FROM validation ORDER BY entry_id, pose").fetchall(),
        )
        db.close()
    return out


def sweep_json(folder: Path) -> dict:
    data = json.loads((folder / "sweep.json").read_text())
    data.pop("cost")  # timings differ between runs; everything else must not
    return data


def sweep(config, out, *extra):
    return main(["sweep", str(config), *GRID, "--seeds", "2", "--out", str(out), "--quiet", *extra])


@pytest.fixture(scope="module")
def one_job(tmp_path_factory):
    """The tiny sweep on one job, which the other backends' sweeps are compared with:
    (its config, its folder; read only)."""
    folder = tmp_path_factory.mktemp("one-job")
    config = folder / "tiny.toml"
    config.write_text(TINY)
    assert sweep(config, folder / "one", "--jobs", "1") == 0
    return config, folder / "one"


def test_a_sweep_is_the_same_with_one_or_two_jobs(one_job, tmp_path):
    config, first = one_job
    assert sweep(config, tmp_path / "two", "--jobs", "2") == 0
    one = sweep_json(first)
    assert one == sweep_json(tmp_path / "two")
    assert databases(first) == databases(tmp_path / "two")
    assert len(one["cells"]) == 4 and one["grid"]["sensor_noise"] == [0, 0.05]
    assert {c["params"]["algorithms.restart.restart_after"] for c in one["cells"]} == {2, 4}
    for cell in one["cells"]:
        assert cell["seeds"] == [5, 6]
        assert set(cell["claims"]) == {"larger_hall_of_fame", "no_validation_loss"}
        assert cell["claims"]["no_validation_loss"]["of"] == 2
    assert len(databases(first)) == 8  # 4 cells x 2 seeds
    # a cell's config is what the grid says
    db = sqlite3.connect(first / one["cells"][3]["folder"] / "seed-6" / "results.sqlite")
    stored = json.loads(db.execute("SELECT value FROM meta WHERE key = 'config'").fetchone()[0])
    assert stored["sensor_noise"] == 0.05 and stored["seed"] == 6
    assert stored["algorithms"]["restart"]["restart_after"] == 4
    md = (first / "report.md").read_text()
    assert "| sensor_noise | algorithms.restart.restart_after |" in md and "Cost: a cell" in md
    for claim in ("larger_hall_of_fame", "no_validation_loss"):
        assert (first / f"sweep-{claim}.png").stat().st_size > 1000


def test_report_on_a_sweep_rebuilds_the_same_sweep(config, tmp_path):
    out = tmp_path / "s"
    assert (
        main(
            [
                "sweep",
                str(config),
                "--grid",
                "motor_noise=0,0.1",
                "--seeds",
                "2",
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    before = sweep_json(out)
    (out / "sweep.json").unlink()
    (out / "report.md").unlink()
    assert main(["report", str(out), "--quiet"]) == 0
    assert sweep_json(out) == before
    assert "| motor_noise |" in (out / "report.md").read_text()  # one key: lines with CIs
    assert (out / "sweep-no_validation_loss.png").exists()


@pytest.mark.slow
def slots_run(folder: Path) -> int:
    """The slots the experiments of a sweep folder have run so far (`sweep.slots_done`:
    their databases' checkpoints, a summarised one whole); 0 before its plan is written."""
    if not (folder / sets.PLAN).exists():
        return 0
    return sum(sets.slots_done(task) for task in sets.tasks_of(folder, sets.load_plan(folder)))


def test_a_killed_sweep_resumed_is_the_uninterrupted_sweep(config, tmp_path):
    # Long enough that the kill, polled from the databases' checkpoints, lands mid-sweep on
    # any machine: the parent writes the summaries only after its own start-up, so counting
    # them would race the workers.
    text = TINY.replace("slots = 24", "slots = 3000").replace(
        "checkpoint_every = 5", "checkpoint_every = 100"
    )
    config.write_text(text)
    reference = tmp_path / "reference"
    assert sweep(config, reference, "--jobs", "2") == 0
    total = slots_run(reference)
    killed = tmp_path / "killed"
    command = [sys.executable, "-m", "embevo.cli.main", "sweep", str(config), *GRID]
    command += ["--seeds", "2", "--out", str(killed), "--jobs", "2", "--quiet"]
    proc = subprocess.Popen(command, start_new_session=True)
    deadline = time.monotonic() + 120
    below = set()
    while time.monotonic() < deadline and proc.poll() is None:  # kill once work is under way
        below |= descendants(proc.pid)
        if slots_run(killed) >= total // 3:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)  # the main process only: its workers must die with it
    proc.wait()
    wait_for(lambda: not any(alive(p) for p in below), timeout=2)
    assert not (killed / "sweep.json").exists()
    assert slots_run(killed) < total, "the kill should land before the last slot"
    assert main(["sweep", "--resume", str(killed), "--quiet"]) == 0
    assert sweep_json(killed) == sweep_json(reference)
    assert databases(killed) == databases(reference)


@pytest.mark.parametrize(
    ("grid", "set_item"),
    [
        ("sensr_noise=0,0.1", "sensr_noise=0"),  # an unknown key
        ("sensor_noise=0,-0.1", "sensor_noise=-0.1"),  # a value out of range
        ("algorithms.restart.restart_afterr=2,3", "algorithms.restart.restart_afterr=2"),
        ("algorithms.nope.restart_after=2,3", "algorithms.nope.restart_after=2"),
        ("arena=maze,atlantis", "arena=atlantis"),  # refused when the runs are placed
    ],
)
def test_a_bad_grid_is_refused_as_run_refuses_it(config, tmp_path, capsys, grid, set_item):
    assert main(["run", str(config), "--set", set_item, "--out", str(tmp_path / "r")]) == 2
    run_error = capsys.readouterr().err.removeprefix("embevo run: error: ")
    out = tmp_path / "out"
    assert main(["sweep", str(config), "--grid", grid, "--out", str(out)]) == 2
    assert capsys.readouterr().err.removeprefix("embevo sweep: error: ") == run_error
    assert not out.exists() and not (tmp_path / "r").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--grid", "sensor_noise"], "expected KEY=V1,V2"),
        (["--grid", "sensor_noise=0,,1"], "expected KEY=V1,V2"),
        (["--grid", "seed=1,2"], "set by the sweep"),
        (["--grid", "runs=1,2", "--grid", "runs=3"], "given twice"),
        ([], "at least one --grid"),
    ],
)
def test_a_malformed_grid_is_refused_with_nothing_written(config, tmp_path, capsys, args, message):
    out = tmp_path / "out"
    assert main(["sweep", str(config), *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not out.exists()


def test_reproduce_over_seeds_is_the_same_with_one_or_two_jobs_and_resumes(
    tmp_path, quick_reproduce
):
    assert quick_reproduce.args[-2:] == ["--jobs", "2"]  # (the session's, copied to change)
    shutil.copytree(quick_reproduce.out, tmp_path / "two")
    one_jobs = [*quick_reproduce.args[:-1], "1", "--out", str(tmp_path / "one"), "--quiet"]
    assert main(one_jobs) == 0
    one, two = reproduce_report(tmp_path / "one"), reproduce_report(tmp_path / "two")
    assert one == two
    assert one["seeds"] == [2009, 2010] and [s["seed"] for s in one["per_seed"]] == [2009, 2010]
    assert one["algorithms"] == one["per_seed"][0]["algorithms"]  # the top describes seed 2009
    hall = one["claims"]["larger_hall_of_fame"]
    assert {"ratio_mean", "ci95", "holds_in", "of", "verdict"} <= set(hall) and hall["of"] == 2
    loss = one["claims"]["no_validation_loss"]
    assert {"effect", "ci95", "margin", "holds_in", "of", "verdict"} <= set(loss)
    assert {"by_selection", "margin_sensitivity", "margin_to_hold", "a12", "power"} <= set(loss)
    assert list(loss["by_selection"]) == ["paper", "fraction", "all", "final", "best-per-run"]
    for rule in loss["by_selection"].values():
        assert {"effect", "ci95", "verdict", "holds_in", "of"} <= set(rule)
    assert loss["verdict"] in ("holds", "refuted", "inconclusive")
    md = (tmp_path / "one" / "report.md").read_text()
    assert md.index("## Verdicts") < md.index("## Per seed") < md.index("## The first seed")
    assert "| 2010 |" in md
    for name in ("ratio-per-seed", "validation-effect-forest", "dynamics-online"):
        assert (tmp_path / "one" / f"{name}.png").stat().st_size > 1000

    # an unfinished reproduce: its report says partial, and --resume ends with the same report
    out = tmp_path / "two"
    (out / "seed-2010" / "summary.json").unlink()  # as if killed before seed 2010 finished
    assert main(["report", str(out), "--quiet"]) == 0
    partial = json.loads((out / "report.json").read_text())
    assert partial["partial"] is True and partial["seeds"] == [2009]
    assert "**Partial**" in (out / "report.md").read_text()
    assert main(["reproduce", "--resume", str(out), "--quiet"]) == 0
    resumed = json.loads((out / "report.json").read_text())
    assert resumed["partial"] is False
    assert (
        resumed["claims"] == one["claims"]
        and resumed["per_seed"][1]["algorithms"] == one["per_seed"][1]["algorithms"]
    )
    # `embevo report` on a reproduce folder keeps the paper report
    assert main(["report", str(out), "--quiet"]) == 0
    again = json.loads((out / "report.json").read_text())
    assert again["claims"] == one["claims"] and "hall_of_fame_ratio" in again
    assert main(["reproduce", "--resume", str(out), "--seeds", "3"]) == 2


@pytest.fixture(scope="module")
def local_ray():
    """One local Ray for the Ray tests below (last in this file): the first `--backend ray`
    starts it, the next joins it (Ray's start and its workers' imports cost seconds)."""
    ray = pytest.importorskip("ray")
    yield
    ray.shutdown()


@pytest.mark.slow
def test_a_sweep_on_ray_is_the_same(one_job, local_ray, tmp_path):
    config, local = one_job
    assert sweep(config, tmp_path / "ray", "--jobs", "2", "--backend", "ray") == 0
    assert sweep_json(tmp_path / "ray") == sweep_json(local)
    assert databases(tmp_path / "ray") == databases(local)


@pytest.mark.slow
def test_ray_backend_gives_the_local_results(local_ray, tmp_path):
    local = run_small(tmp_path / "local", 1)
    with new_experiment(tmp_path / "ray", validate(SMALL)) as store:
        execute(store, jobs=2, backend="ray")
    assert results(tmp_path / "ray") == local
