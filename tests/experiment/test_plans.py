"""Every plan checked before anything is written, in under a second, and nothing silent:
limits refused with the count, unfinished experiments said so, verdicts from too few seeds
marked, long plans estimated."""

import signal
import subprocess
import sys
import time

import pytest

from embevo.cli.experiment_commands import (
    MIN_VERDICT_SEEDS,
    _print_sweep,
    _print_verdicts,
    few_seeds,
)
from embevo.cli.main import main
from embevo.experiment import preflight
from embevo.experiment.config import load_config
from embevo.experiment.runner import new_experiment

TINY = """name = "tiny"
seed = 5
runs = 1
slots = 4
recovery_steps = 2
evaluation_steps = 2
[validation]
top = 3
steps = 4
[algorithms.online]
type = "online"
[algorithms.restart]
type = "restart"
"""
NOISES = ",".join(f"{k / 10000:.4f}" for k in range(1000))


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["reproduce", "--seeds", "1000000000"], "expected an integer from 1 to 1,000, got"),
        (["reproduce", "--seeds", "0"], "expected an integer from 1 to 1,000, got 0"),
        (["sweep", "CONFIG", "--grid", f"sensor_noise={NOISES},1"], "1,001 cells, more than"),
        (
            ["sweep", "CONFIG", "--grid", "runs=1,2,3,4,5,6,7,8,9,10,11", "--grid", "slots=1,2"]
            + ["--grid", f"motor_noise={','.join(str(k / 100) for k in range(50))}"],
            "11 x 2 x 50 values make 1,100 cells",
        ),
        (
            ["sweep", "CONFIG", "--grid", f"sensor_noise={NOISES}", "--seeds", "11"],
            "--seeds 11 x 1,000 cells make 11,000 experiments, more than the limit 10,000",
        ),
        (["run", "CONFIG", "--set", "sensor_noise=50"], "'sensor_noise' must be <= 1, got 50"),
        (["run", "CONFIG", "--set", "motor_noise=1.5"], "'motor_noise' must be <= 1"),
        (["run", "CONFIG", "--set", "recovery_steps=1000000000000"], "must be <= 1e+09"),
        (["run", "CONFIG", "--set", "validation.top=1000000000"], "must be <= 1e+06"),
        (["validate", "DIR", "--top", "1000000000000"], "expected an integer <= 1000000"),
    ],
)
def test_a_plan_beyond_the_limits_is_refused_at_once(config, tmp_path, capsys, args, message):
    out = tmp_path / "out"
    argv = [str(config) if a == "CONFIG" else str(tmp_path) if a == "DIR" else a for a in args]
    if argv[0] != "validate":
        argv += ["--out", str(out)]
    start = time.process_time()  # CPU: a shared machine's load does not count
    try:
        code = main(argv)
    except SystemExit as stop:  # argparse's usage error
        code = stop.code
    took = time.process_time() - start
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err
    assert not out.exists()
    assert took < 5  # CPU seconds: well under one


def test_a_sweep_too_big_for_the_disk_is_refused_all_together(
    config, tmp_path, capsys, monkeypatch
):
    """Each cell fits; the cells x seeds together do not."""
    one = preflight.disk_bytes(load_config(config))
    monkeypatch.setattr(preflight, "free_disk", lambda folder: one * 5)  # room for 5
    out = tmp_path / "out"
    argv = ["sweep", str(config), "--grid", "sensor_noise=0,0.1,0.2", "--seeds", "2"]
    assert main([*argv, "--out", str(out)]) == 2
    assert "6 experiments need at least" in capsys.readouterr().err
    assert not out.exists()


def test_a_plan_over_an_hour_prints_its_estimate(config, tmp_path):
    """The estimate comes before anything runs; SIGTERM then stops the run (whose one slot
    of 10**9 steps takes minutes) with the line that says how to go on."""
    out = tmp_path / "long"
    proc = subprocess.Popen(
        [sys.executable, "-m", "embevo.cli.main", "run", str(config), "--out", str(out)]
        + ["--set", "evaluation_steps=1000000000", "--set", "slots=20", "--jobs", "2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        first = proc.stderr.readline()
        deadline = time.monotonic() + 60
        while not (out / "results.sqlite").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        rest = proc.stderr.read()
        proc.wait(timeout=30)
    finally:
        proc.kill()
    assert first.startswith("embevo run: this run is about ")
    assert "hours of computing on one core" in first and "with --jobs 2" in first
    assert proc.returncode == 130
    assert rest == f"embevo run: interrupted; go on with embevo run --resume {out}\n"
    assert preflight.estimate_note(3000, 1, "x") is None  # under an hour: nothing said


def test_an_unfinished_experiment_says_so(config, tmp_path, capsys):
    folder = tmp_path / "made"
    new_experiment(folder, load_config(config)).close()  # made, not run
    assert main(["validate", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "nothing to validate yet: 0 of 2 runs have ended" in err
    assert f"embevo run --resume {folder}" in err
    assert main(["report", str(folder)]) == 0
    assert "(partial: 0 of 2 runs ended)" in capsys.readouterr().out
    md = (folder / "report.md").read_text()
    assert "Highest validation median: **" not in md
    assert "No highest validation median: the runs have not all ended." in md


def test_out_refuses_a_folder_of_other_files_and_resume_says_when_all_ended(
    config, tmp_path, capsys
):
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    for argv in (["run", str(config)], ["sweep", str(config), "--grid", "slots=2,3"]):
        assert main([*argv, "--out", str(other), "--quiet"]) == 2
        assert "holds other files (notes.txt) and no experiment" in capsys.readouterr().err
    assert sorted(p.name for p in other.iterdir()) == ["notes.txt"]
    done = tmp_path / "done"
    assert main(["run", str(config), "--out", str(done), "--quiet"]) == 0
    assert main(["run", "--resume", str(done)]) == 0
    assert capsys.readouterr().out.startswith(f"nothing to resume: all 2 runs of {done} had ended")
    assert main(["validate", str(done), "--top", "1000"]) == 0
    out = capsys.readouterr().out
    assert "(--top 1,000 is more than its" in out and "all validated)" in out


def test_verdicts_from_too_few_seeds_are_marked(tmp_path, capsys):
    claim = {"verdict": "refuted", "ratio_mean": 0.5, "ci95": [0.4, 0.6], "holds_in": 0, "of": 2}
    loss = {"verdict": "holds", "effect": 1.0, "ci95": [0.5, 1.5], "margin": 0.1}
    report = {"seeds": [1, 2], "claims": {"larger_hall_of_fame": claim}}
    report["claims"]["no_validation_loss"] = {**loss, "holds_in": 2, "of": 2}
    _print_verdicts(tmp_path, report)
    out = capsys.readouterr().out
    assert (
        f"larger_hall_of_fame: refuted (from 2 seeds: a verdict needs at least {MIN_VERDICT_SEEDS})"
        in out
    )
    assert "no_validation_loss: holds (from 2 seeds" in out
    assert few_seeds(MIN_VERDICT_SEEDS) == ""
    cell = {"params": {"slots": 3}, "seeds": [1, 2, 3], "claims": {"larger_hall_of_fame": claim}}
    _print_sweep(tmp_path, {"seeds": [1, 2, 3], "cells": [cell]})
    assert "slots=3: larger_hall_of_fame refuted (from 3 seeds: a verdict needs" in (
        capsys.readouterr().out
    )


def test_a_second_resume_of_a_running_set_is_refused_naming_its_command(tmp_path, capsys):
    from embevo.experiment import sweep as sets
    from embevo.experiment.config import paper_config
    from embevo.experiment.lock import FolderLock

    folder = tmp_path / "paper"
    config = paper_config(runs=1, slots=2)
    cells = [{"params": {}, "folder": "", "config": config.to_dict()}]
    sets.write_plan(folder, {"kind": "reproduce", "seeds": [2009], "grid": {}, "cells": cells})
    held = FolderLock(folder)  # as a running `embevo reproduce` holds it
    try:
        assert main(["reproduce", "--resume", str(folder), "--quiet"]) == 2
    finally:
        held.release()
    err = capsys.readouterr().err
    assert f"then `embevo reproduce --resume {folder}`" in err and "embevo run" not in err
