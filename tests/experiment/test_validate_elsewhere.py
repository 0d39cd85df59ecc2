"""`embevo validate --arena/--robot/--poses/--name`: named validations beside the paper's."""

import json
import sqlite3

import numpy as np
import pytest

from embevo.cli.main import main
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.store import Store
from embevo.experiment.validate import (
    NAMED_TABLE,
    current_validation,
    named_validation,
    named_validations,
)

SMALL = {
    "name": "small",
    "seed": 7,
    "arena": "maze",
    "runs": 2,
    "slots": 60,
    "recovery_steps": 2,
    "evaluation_steps": 10,
    "validation": {"top": 3, "steps": 12},
    "algorithms": {"online": {"type": "online"}, "restart": {"type": "restart"}},
}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    path = tmp_path_factory.mktemp("elsewhere") / "e"
    with new_experiment(path, validate(SMALL)) as store:
        execute(store)
    assert main(["validate", str(path), "--quiet"]) == 0
    return path


def _tables(path):
    with sqlite3.connect(path / "results.sqlite") as con:
        return {r[0] for r in con.execute("SELECT name FROM sqlite_master")}


def test_the_default_place_under_a_name_is_the_papers_validation_and_leaves_it(folder):
    assert NAMED_TABLE not in _tables(folder)  # a database from before: read as none
    with Store(folder) as store:
        assert named_validations(store) == {} and named_validation(store, "x", "online") == []
        before = {label: store.validation(label) for label in ("online", "restart")}
        meta = store.get_meta("validation")
    assert main(["validate", str(folder), "--name", "again", "--quiet"]) == 0
    assert NAMED_TABLE in _tables(folder)  # gained when first needed
    with Store(folder) as store:
        for label in ("online", "restart"):
            assert named_validation(store, "again", label) == before[label]  # bit-identical
            assert store.validation(label) == before[label]  # the paper's is untouched
        assert store.get_meta("validation") == meta
        described = named_validations(store)["again"]
    assert described["arena"] == "maze" and described["poses"] == "reference"
    assert described["arena_file"] is None  # the experiment's stored copy
    assert described["top"] == 3 and described["counts"] == {"online": 3, "restart": 3}


def test_random_poses_are_reproducible_and_named_by_default(folder):
    argv = ["validate", str(folder), "--arena", "open", "--poses", "random:4", "--quiet"]
    assert main(argv) == 0
    with Store(folder) as store:
        first = named_validation(store, "open-random4", "restart")
        poses = store.db.execute(
            f"SELECT DISTINCT pose FROM {NAMED_TABLE} WHERE name = 'open-random4' ORDER BY pose"
        ).fetchall()
        paper = current_validation(store, "restart")
    assert [p for (p,) in poses] == [f"random-{k}" for k in range(4)]
    with Store(folder) as store:
        source = named_validations(store)["open-random4"]["arena_file"]
    assert source["path"] is None and len(source["sha256"]) == 64  # a shipped arena
    assert main([*argv, "--name", "twice"]) == 0
    with Store(folder) as store:
        assert named_validation(store, "twice", "restart") == first  # same seed, same poses
        assert current_validation(store, "restart") == paper
        assert len(first) == 3 and [v for _, v in first] != [v for v in paper]


def test_the_report_shows_the_validations_side_by_side(folder):
    assert main(["validate", str(folder), "--arena", "loop", "--name", "loop", "--quiet"]) == 0
    assert main(["report", str(folder), "--quiet"]) == 0
    data = json.loads((folder / "report.json").read_text())
    named = data["named_validations"]["loop"]
    with Store(folder) as store:
        values = [v for _, v in named_validation(store, "loop", "online")]
    assert named["arena"] == "loop" and named["current"] is True
    assert named["algorithms"]["online"]["median"] == pytest.approx(float(np.median(values)))
    text = (folder / "report.md").read_text()
    assert "## Validations elsewhere" in text
    header = next(line for line in text.splitlines() if line.startswith("| algorithm | paper:"))
    assert "loop: `loop`, `paper-sim`, reference poses" in header
    row = next(line for line in text.splitlines() if line.startswith("| online | ") and "[" in line)
    assert row.count("(3)") == len(data["named_validations"]) + 1


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--poses", "random:x"], "--poses random:x: expected random:K"),
        (["--name", "a b"], "--name 'a b': expected up to 64 letters"),
        (["--robot", "thymio"], "--robot thymio: its controller has 16 weights"),
        (["--arena", "nowhere"], "unknown arena 'nowhere'"),
    ],
)
def test_bad_options_are_one_line_errors(folder, args, message, capsys):
    assert main(["validate", str(folder), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_an_arena_file_is_recorded_by_path_and_digest(folder, tmp_path):
    from importlib import resources

    copy = tmp_path / "my-maze.toml"
    copy.write_text((resources.files("embevo.sim") / "arenas" / "maze.toml").read_text())
    assert main(["validate", str(folder), "--arena", str(copy), "--name", "file", "--quiet"]) == 0
    with Store(folder) as store:
        source = named_validations(store)["file"]["arena_file"]
        same = named_validation(store, "file", "online")  # the maze itself: the paper's values
        assert same == store.validation("online")
    assert source["path"] == str(copy.resolve()) and len(source["sha256"]) == 64
