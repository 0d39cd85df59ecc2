"""Code a config names runs only when the user chose it (docs/config.md, "Security"): a
module in the working folder or in a results folder is never imported unasked."""

import os
import sys

import pytest

from embevo.cli.main import main
from embevo.experiment.config import load_config
from embevo.experiment.runner import new_experiment
from embevo.sim.user_fitness import load_fitness

# The module a stranger's config names: importing it leaves a marker file.
MODULE = """
import pathlib
pathlib.Path({marker!r}).write_text("imported")
{body}
"""
BODY = """
import random


def score(readings, speeds, pose, start, step):
    return speeds[0]


class Algo:
    def __init__(self, *, n_genes, seed):
        self.rng = random.Random(seed)
        self.n = n_genes
        self.first = True

    def ask(self):
        return [self.rng.uniform(-1, 1) for _ in range(self.n)]

    def tell(self, fitness):
        event, self.first = ("initial" if self.first else "rejected"), False
        return event
"""
CONFIG = """
name = "stranger"
runs = 1
slots = {slots}
recovery_steps = 2
evaluation_steps = 3
checkpoint_every = 4
fitness = "{fitness}"
[validation]
top = 2
steps = 3
[algorithms.a]
type = "pwn:Algo"
[algorithms.b]
type = "online"
"""


@pytest.fixture
def world(tmp_path, monkeypatch):
    """A working folder holding `pwn.py` (on sys.path as `python -m` puts it), a folder
    `trusted` with a harmless `pwn.py`, and two results folders made with `trusted`
    allowed: `done` (run to its end, with the fitness `pwn:score`) and `made` (not run),
    each holding a `pwn.py` of its own. Returns (working folder, marker path)."""
    marker = tmp_path / "marker"
    trusted, work = tmp_path / "trusted", tmp_path / "work"
    trusted.mkdir()
    work.mkdir()
    (trusted / "pwn.py").write_text(BODY)
    monkeypatch.setenv("EMBEVO_PLUGINS", str(trusted))
    (work / "fit.toml").write_text(CONFIG.format(slots=8, fitness="pwn:score"))
    (work / "plain.toml").write_text(CONFIG.format(slots=8, fitness="obstacle-avoidance"))
    assert main(["run", str(work / "fit.toml"), "--out", str(work / "done"), "--quiet"]) == 0
    new_experiment(work / "made", load_config(work / "plain.toml")).close()
    sys.modules.pop("pwn", None)
    load_fitness.cache_clear()  # as in a new process: nothing imported yet
    monkeypatch.delenv("EMBEVO_PLUGINS")
    evil = MODULE.format(marker=str(marker), body=BODY)
    for folder in (work, work / "done", work / "made"):
        (folder / "pwn.py").write_text(evil)
    monkeypatch.chdir(work)
    monkeypatch.setattr(sys, "path", ["", str(work), *sys.path])
    yield work, marker
    sys.modules.pop("pwn", None)
    load_fitness.cache_clear()


@pytest.mark.parametrize(
    ("args", "code"),
    [
        (["run", "fit.toml", "--out", "new"], 2),
        (["sweep", "plain.toml", "--grid", "slots=4,8", "--out", "new"], 2),
        (["run", "--resume", "made"], 2),  # its runs must build the class: refused
        (["validate", "done"], 2),  # validating runs the fitness: refused
        (["report", "done"], 2),
        (["export", "done"], 0),  # reading results runs no code
        (["plot", "done"], 0),
        (["validate", "made"], 2),  # its runs have not ended: nothing to validate yet
    ],
)
def test_a_module_in_the_working_or_results_folder_is_never_imported_unasked(
    world, capsys, args, code
):
    work, marker = world
    assert main(args) == code
    err = capsys.readouterr().err
    assert not marker.exists()
    assert "pwn" not in sys.modules
    assert not (work / "new").exists()
    if code and args != ["validate", "made"]:
        assert err.count("\n") == 1 and "module 'pwn'" in err
        assert "--plugins" in err and "EMBEVO_PLUGINS" in err


def test_a_folder_named_with_plugins_is_imported_from(world):
    """The refusals above are the rule, not a broken import: named, the module runs."""
    work, marker = world
    assert main(["run", "--resume", "made", "--plugins", str(work / "made"), "--quiet"]) == 0
    assert marker.read_text() == "imported"
    assert os.environ["EMBEVO_PLUGINS"] == str(work / "made")  # inherited by the workers


def test_a_symlinked_database_is_refused(world, capsys):
    work, _ = world
    (work / "link").mkdir()
    (work / "link" / "results.sqlite").symlink_to(work / "done" / "results.sqlite")
    assert main(["export", "link"]) == 2
    assert "is a symbolic link" in capsys.readouterr().err
