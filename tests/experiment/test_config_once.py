"""A config is checked once per process, and a resume refuses a checkpoint whose algorithm
parameters are not the config's."""

from __future__ import annotations

import json
import sqlite3
import tomllib

import pytest

from embevo.cli.main import main
from embevo.errors import EmbevoError
from embevo.experiment import config as config_module
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.store import Store

TOML = (
    'name = "once"\nseed = 3\nruns = 2\nslots = 4\ncheckpoint_every = 2\n'
    "recovery_steps = 2\nevaluation_steps = 5\n[validation]\ntop = 2\nsteps = 5\n"
    '[algorithms.online]\ntype = "online"\n[algorithms.restart]\ntype = "restart"\n'
)
SMALL = tomllib.loads(TOML)


@pytest.fixture
def count_checks(monkeypatch):
    calls = []
    original = config_module.validate

    def counting(*args, **kwargs):
        calls.append(kwargs.get("where", args[1] if len(args) > 1 else "config"))
        return original(*args, **kwargs)

    monkeypatch.setattr(config_module, "validate", counting)
    return calls


def test_a_run_and_its_resume_check_the_config_once_each(tmp_path, count_checks):
    path = tmp_path / "c.toml"
    path.write_text(TOML)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    assert len(count_checks) == 1, count_checks
    assert main(["run", "--resume", str(tmp_path / "out"), "--quiet"]) == 0
    assert len(count_checks) == 2, count_checks


def test_a_store_checks_its_config_once(tmp_path, count_checks):
    with new_experiment(tmp_path / "e", validate(SMALL)):
        pass
    count_checks.clear()
    with Store(tmp_path / "e") as store:
        assert store.config() is store.config()
    assert len(count_checks) == 1


def _tamper(folder, change) -> None:
    db = sqlite3.connect(folder / "results.sqlite")
    with db:
        run_id, raw = db.execute("SELECT run_id, state FROM checkpoints ORDER BY run_id").fetchone()
        state = json.loads(raw)
        change(state["algorithm"])
        db.execute("UPDATE checkpoints SET state = ? WHERE run_id = ?", (json.dumps(state), run_id))
    db.close()


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (lambda s: s["params"].update(sigma_init=s["params"]["sigma_init"] * 2), "sigma_init"),
        (lambda s: s["params"].update(seed=s["params"]["seed"] + 1), "seed"),
    ],
)
def test_a_resume_refuses_a_checkpoint_the_config_did_not_make(tmp_path, change, named):
    folder = tmp_path / "e"
    new_experiment(folder, validate(SMALL)).close()
    _tamper(folder, change)
    with Store(folder) as store, pytest.raises(EmbevoError) as caught:
        execute(store)
    message = str(caught.value)
    assert "run 1" in message and named in message and "\n" not in message
    with Store(folder) as store:
        assert store.progress()[0] == 0  # refused before any slot ran


def test_an_untouched_checkpoint_resumes(tmp_path):
    folder = tmp_path / "e"
    new_experiment(folder, validate(SMALL)).close()
    with Store(folder) as store:
        execute(store)
        assert store.progress() == (2 * 2 * 4, 4)
