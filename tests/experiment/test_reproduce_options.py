"""`embevo reproduce` options of the claims: --seeds auto, --selection, --margin-abs."""

import json
import shutil

import pytest

from embevo.analysis.claims import spending_levels
from embevo.cli.main import main
from embevo.experiment.store import Store


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--max-seeds", "5"], "--max-seeds goes with --seeds auto"),
        (["--margin", "0.1", "--margin-abs", "2"], "not both"),
        (["--selection", "paper,best"], "unknown selection rule 'best'"),
        (["--seeds", "many"], "expected an integer"),
    ],
)
def test_bad_claim_options_are_refused_in_one_line(tmp_path, capsys, args, message):
    out = tmp_path / "r"
    try:
        status = main(["reproduce", "--quick", "--out", str(out), *args])
    except SystemExit as stop:  # argparse's usage error: the usage, then one line
        status = stop.code
    assert status == 2
    last = capsys.readouterr().err.rstrip("\n").splitlines()[-1]
    assert message in last
    assert not out.exists()


def test_seeds_auto_adds_batches_until_decided_or_the_cap(tmp_path):
    out = tmp_path / "auto"
    args = ["reproduce", "--quick", "--seeds", "auto", "--max-seeds", "4"]
    args += ["--selection", "paper,final", "--margin-abs", "0.5", "--jobs", "1"]
    assert main([*args, "--out", str(out), "--quiet"]) == 0
    report = json.loads((out / "report.json").read_text())
    seq = report["sequential"]
    assert seq["batch"] == 3 and seq["max_seeds"] == 4
    assert seq["seeds_used"] == len(report["seeds"]) in (3, 4)
    looks = [look["seeds"] for look in seq["looks"]]
    assert looks == [3, 4][: len(looks)] and looks[-1] == seq["seeds_used"]
    assert [look["level"] for look in seq["looks"]] == pytest.approx(spending_levels(looks, 4))
    last = seq["looks"][-1]["verdicts"]
    decided = "inconclusive" not in last.values()
    assert seq["stopped"] == ("every verdict is decided" if decided else "the cap of 4 seeds")
    assert last["no_validation_loss"] == report["claims"]["no_validation_loss"]["verdict"]
    loss = report["claims"]["no_validation_loss"]
    assert loss["margin"] == 0.5 and list(loss["by_selection"]) == ["paper", "final"]
    assert "Seeds chosen by the data" in (out / "report.md").read_text()
    assert main(["report", str(out), "--quiet"]) == 0  # `embevo report` keeps the looks
    again = json.loads((out / "report.json").read_text())
    assert again["sequential"] == seq and again["claims"] == report["claims"]


def test_a_folder_from_before_the_selection_rules_reports_as_a_new_one(tmp_path, quick_reproduce):
    out = tmp_path / "r"
    shutil.copytree(quick_reproduce.out, out)  # reproduce --quick --seeds 2, made by this embevo
    fresh = json.loads((out / "report.json").read_text())
    # as an older embevo left it: summaries without runs, a validation of the best 50 only
    # (its meta without `covers`), a plan whose config has no validation.selection
    plan = json.loads((out / "plan.json").read_text())
    del plan["cells"][0]["config"]["validation"]["selection"]
    (out / "plan.json").write_text(json.dumps(plan))
    for seed in (2009, 2010):
        folder = out / f"seed-{seed}"
        summary = json.loads((folder / "summary.json").read_text())
        del summary["runs"]
        (folder / "summary.json").write_text(json.dumps(summary))
        assert main(["validate", str(folder), "--top", "50", "--quiet"]) == 0
        with Store(folder) as store:
            meta = store.get_meta("validation")
            del meta["covers"]
            store.set_meta("validation", meta)
    assert main(["report", str(out), "--quiet"]) == 0
    again = json.loads((out / "report.json").read_text())
    assert again["claims"] == fresh["claims"] and again["per_seed"] == fresh["per_seed"]
