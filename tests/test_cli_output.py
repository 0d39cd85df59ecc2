"""Console output fit to read: counts in words, rounded numbers, no Python dicts, --quiet."""

import statistics
from pathlib import Path

from embevo.cli.main import main
from embevo.experiment.store import Store

PAPER = str(Path(__file__).resolve().parents[1] / "examples" / "paper.toml")
SMALL = ["--set", "runs=2", "--set", "slots=40", "--set", "recovery_steps=5"]
SMALL += ["--set", "evaluation_steps=5", "--set", "validation.steps=10"]


def test_run_and_validate_speak_plainly(tmp_path, capsys):
    folder = tmp_path / "x"
    assert main(["run", PAPER, "--out", str(folder), *SMALL]) == 0
    out = capsys.readouterr().out
    assert "4 runs done (2 per algorithm)" in out
    assert "{" not in out and "longest reign" in out
    assert main(["validate", str(folder), "--top", "8"]) == 0
    capsys.readouterr()
    assert main(["validate", str(folder), "--top", "3"]) == 0
    lines = capsys.readouterr().out.splitlines()
    with Store(folder) as store:
        best = {e["entry_id"] for e in store.hall_of_fame("online")[:3]}
        values = [v for i, v in store.validation("online") if i in best]
    assert lines[0] == (
        f"online: 3 entries validated, median validation fitness {statistics.median(values):.2f}"
    )
    assert main(["validate", str(folder), "--top", "3", "--quiet"]) == 0
    assert capsys.readouterr().out == ""
