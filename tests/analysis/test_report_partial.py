"""`embevo report` on an unfinished experiment says it is partial, and its validation is
redone once the resumed experiment's hall of fame exists (never a stale, empty record)."""

import json

import pytest

from embevo.cli.main import main
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment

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


class Stop(Exception):
    pass


def _stop(*_args):
    raise Stop


def test_report_of_an_unfinished_experiment_is_partial_then_right_after_resume(tmp_path, capsys):
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    with new_experiment(whole, validate(SMALL)) as store:
        execute(store)
    with new_experiment(cut, validate(SMALL)) as store, pytest.raises(Stop):
        execute(store, progress=_stop)  # stopped after its first chunk

    assert main(["report", str(cut)]) == 0
    partial = json.loads((cut / "report.json").read_text())
    assert partial["partial"] is True and partial["runs_finished"] < partial["runs_total"]
    assert "**Partial**" in (cut / "report.md").read_text()
    assert "(partial:" in capsys.readouterr().out

    assert main(["run", "--resume", str(cut), "--quiet"]) == 0
    assert main(["report", str(cut), "--quiet"]) == 0
    assert main(["report", str(whole), "--quiet"]) == 0
    resumed = json.loads((cut / "report.json").read_text())
    reference = json.loads((whole / "report.json").read_text())
    assert resumed["partial"] is False and "**Partial**" not in (cut / "report.md").read_text()
    for label in ("online", "restart"):
        assert resumed["algorithms"][label]["validation"]["n"] == 6
        assert resumed["algorithms"][label] == reference["algorithms"][label]


def test_report_uses_the_entries_the_last_validation_covered(tmp_path):
    with new_experiment(tmp_path, validate(SMALL)) as store:
        execute(store)
    assert main(["validate", str(tmp_path), "--top", "8", "--quiet"]) == 0
    assert main(["validate", str(tmp_path), "--top", "3", "--quiet"]) == 0
    assert main(["report", str(tmp_path), "--quiet"]) == 0
    report = json.loads((tmp_path / "report.json").read_text())
    assert all(a["validation"]["n"] == 3 for a in report["algorithms"].values())
