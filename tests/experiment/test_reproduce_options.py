"""`embevo reproduce` options of the claims: --seeds auto, --selection, --margin-abs."""

import json

import pytest

from embevo.analysis.claims import spending_levels
from embevo.cli.main import main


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
