"""Every reader uses the current validation, and an experiment is judged from its stored
arena whatever the current folder (provenance)."""

import json
import os
from importlib import resources

from test_report_partial import SMALL

from embevo.analysis.summary import summarise
from embevo.cli.main import main
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.store import Store


def test_a_later_smaller_validation_replaces_a_larger_one_for_every_reader(tmp_path):
    with new_experiment(tmp_path / "e", validate(SMALL)) as store:
        execute(store)
    folder = str(tmp_path / "e")
    assert main(["validate", folder, "--top", "0", "--quiet"]) == 0
    assert main(["validate", folder, "--top", "4", "--quiet"]) == 0
    with Store(folder) as store:
        summary = summarise(store)
        best = {label: store.hall_of_fame_ids(label, top=4) for label in ("online", "restart")}
        for label in ("online", "restart"):
            assert sorted(i for i, _ in store.validation(label)) == sorted(best[label])
    for label in ("online", "restart"):
        assert len(summary["validation"][label]) == 4
        assert summary["report"]["algorithms"][label]["validation"]["n"] == 4
        validated = sum(v is not None for run in summary["runs"][label] for v in run["values"])
        assert validated == 4
    assert summary["report"]["protocol"]["validation"]["top"] == 4
    assert main(["report", folder, "--quiet"]) == 0
    assert (
        "validation of the best 4 hall-of-fame entries"
        in (tmp_path / "e" / "report.md").read_text()
    )


def test_an_experiment_is_judged_on_its_stored_arena_from_any_folder(tmp_path, capsys):
    arenas = resources.files("embevo.sim") / "arenas"
    arena = tmp_path / "arena.toml"
    arena.write_text((arenas / "maze.toml").read_text())
    with new_experiment(tmp_path / "e", validate({**SMALL, "arena": str(arena)})) as store:
        execute(store)
        provenance = store.get_meta("provenance")
    assert {"arena", "embevo_version", "python", "numpy", "numba", "command_line"} <= set(
        provenance
    )
    assert provenance["arena"]["content"] == arena.read_text()
    assert len(provenance["arena"]["sha256"]) == 64
    assert main(["validate", str(tmp_path / "e"), "--quiet"]) == 0
    with Store(tmp_path / "e") as store:
        before = store.validation("online")
    arena.write_text((arenas / "open.toml").read_text())  # the file changed since the run
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    cwd = os.getcwd()
    os.chdir(elsewhere)
    try:
        capsys.readouterr()
        assert main(["validate", str(tmp_path / "e"), "--quiet"]) == 0
        assert main(["report", str(tmp_path / "e"), "--quiet"]) == 0
    finally:
        os.chdir(cwd)
    with Store(tmp_path / "e") as store:
        assert store.validation("online") == before  # the stored copy, not the changed file
    assert "has changed since the run; using the copy stored" in capsys.readouterr().err
    assert json.loads((tmp_path / "e" / "report.json").read_text())["algorithms"]
