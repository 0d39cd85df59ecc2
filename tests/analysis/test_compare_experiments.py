"""`embevo compare`: several experiments' algorithms in one table, with the report's statistics."""

import json

import numpy as np
import pytest

from embevo.analysis import compare_experiments as ce
from embevo.cli.main import main
from embevo.errors import EmbevoError
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.store import Store
from embevo.experiment.validate import current_validation

SMALL = {
    "name": "small",
    "seed": 3,
    "arena": "field",
    "runs": 3,
    "slots": 120,
    "recovery_steps": 2,
    "evaluation_steps": 10,
    "validation": {"top": 3, "steps": 8},
    "algorithms": {"online": {"type": "online"}, "restart": {"type": "restart"}},
}


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    root = tmp_path_factory.mktemp("compare")
    made = []
    for name, seed in (("a", 3), ("b", 5)):
        with new_experiment(root / name, validate({**SMALL, "seed": seed})) as store:
            execute(store)
        assert main(["validate", str(root / name), "--quiet"]) == 0
        made.append(root / name)
    return made


def test_an_experiment_against_itself_differs_by_nothing(folders):
    a = str(folders[0])
    groups = ce.gather([a, a], ["first", "again"])
    rows = ce.compare(groups)["groups"]
    assert [(r["experiment"], r["algorithm"]) for r in rows] == [
        ("first", "online"),
        ("first", "restart"),
        ("again", "online"),
        ("again", "restart"),
    ]
    same = rows[2]["against_first"]  # again/online against first/online
    assert same["same_seeds"] and same["seeds_paired"] == 1
    assert same["hall_of_fame_ratio"] == pytest.approx(1.0)
    assert same["validation_difference"] == pytest.approx(0.0)
    assert same["a12"] == pytest.approx(0.5)
    other = rows[1]["against_first"]  # restart against online: a CI around its estimate
    low, high = other["validation_difference_ci95"]
    assert low <= other["validation_difference"] <= high


def test_each_row_is_its_algorithms_runs_and_validation(folders):
    groups = ce.gather(folders)
    rows = ce.compare(groups)["groups"]
    for row, folder in zip(rows[::2], folders, strict=True):
        assert row["experiment"] == folder.name and row["seeds"] == 1 and row["runs"] == 3
    for row, group in zip(rows, groups, strict=True):
        assert (row["experiment"], row["algorithm"]) == (group.name, group.algorithm)
        folder = folders[0] if row["experiment"] == "a" else folders[1]
        with Store(folder) as store:
            values = current_validation(store, row["algorithm"])
            sizes = store.db.execute(
                "SELECT COUNT(h.entry_id) FROM runs r LEFT JOIN hall_of_fame h USING (run_id)"
                " WHERE r.algorithm = ? GROUP BY r.run_id",
                (row["algorithm"],),
            ).fetchall()
        assert row["validated"] == len(values) == 3 * 1  # the best validation.top of the hall
        assert row["validation"]["median"] == pytest.approx(float(np.median(values)))
        assert row["hall_of_fame_per_run"]["median"] == float(np.median([s for (s,) in sizes]))
    far = rows[2]["against_first"]  # b has other seeds: paired in order, and said so
    assert not far["same_seeds"] and far["seeds_paired"] == 1


def test_the_command_writes_its_table_figure_and_json(folders, tmp_path, capsys):
    out = tmp_path / "cmp"
    argv = ["compare", *map(str, folders), "--label", "arena A", "--label", "arena B"]
    assert main([*argv, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| arena B | restart | 1 | 3 |" in printed
    assert "no root seed in common with the reference" in printed
    data = json.loads((out / "compare.json").read_text())
    assert data["reference"] == "arena A online" and len(data["groups"]) == 4
    assert (out / "compare.png").stat().st_size > 1000
    assert (out / "compare.md").read_text() in printed


@pytest.mark.parametrize(
    ("labels", "message"),
    [(["x", "x"], "the same label"), (["x", "y", "z"], "--label given 3 times")],
)
def test_bad_labels_are_one_line_errors(folders, labels, message):
    with pytest.raises(EmbevoError, match=message):
        ce.gather(folders, labels)


def test_one_algorithm_alone_is_nothing_to_compare(tmp_path, capsys):
    config = {**SMALL, "runs": 1, "slots": 20, "algorithms": {"online": {"type": "online"}}}
    with new_experiment(tmp_path / "one", validate(config)) as store:
        execute(store)
    assert main(["compare", str(tmp_path / "one"), "--out", str(tmp_path / "c")]) == 2
    assert "nothing to compare" in capsys.readouterr().err


def test_a_sweeps_cells_are_rows_and_its_seeds_the_replicates(folders, tmp_path):
    config = tmp_path / "tiny.toml"
    config.write_text(
        'name = "tiny"\nseed = 3\narena = "field"\nruns = 3\nslots = 40\nrecovery_steps = 2\n'
        "evaluation_steps = 5\n[validation]\ntop = 2\nsteps = 5\n"
        '[algorithms.online]\ntype = "online"\n[algorithms.restart]\ntype = "restart"\n'
    )
    sweep = tmp_path / "sweep"
    argv = [
        "sweep",
        str(config),
        "--grid",
        "slots=30,40",
        "--seeds",
        "2",
        "--out",
        str(sweep),
        "--jobs",
        "1",
    ]
    assert main(argv) == 0
    rows = ce.compare(ce.gather([folders[0], sweep], ["a", "grid"]))["groups"]
    names = [(r["experiment"], r["algorithm"], r["seeds"], r["runs"]) for r in rows[2:]]
    assert names == [
        ("grid [slots=30]", "online", 2, 6),
        ("grid [slots=30]", "restart", 2, 6),
        ("grid [slots=40]", "online", 2, 6),
        ("grid [slots=40]", "restart", 2, 6),
    ]
    for row in rows[2:]:  # seed 3 is a's too: compared on it, paired
        against = row["against_first"]
        assert against["same_seeds"] and against["seeds_paired"] == 1
        assert row["validated"] == 2 * 2  # the best 2 of each seed's hall of fame
