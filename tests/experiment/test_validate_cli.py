"""`embevo validate --top K` reports the K entries it validated, not all validated so far."""

import statistics

from embevo.cli.main import main
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.store import Store

SMALL = {
    "name": "small",
    "seed": 5,
    "runs": 2,
    "slots": 24,
    "recovery_steps": 5,
    "evaluation_steps": 5,
    "validation": {"top": 6, "steps": 10},
    "algorithms": {"online": {"type": "online"}},
}


def test_validate_top_prints_the_median_of_the_k_entries_it_validated(tmp_path, capsys):
    with new_experiment(tmp_path, validate(SMALL)) as store:
        execute(store)
    assert main(["validate", str(tmp_path), "--top", "8"]) == 0
    capsys.readouterr()
    assert main(["validate", str(tmp_path), "--top", "3"]) == 0
    line = capsys.readouterr().out.strip()
    with Store(tmp_path) as store:
        validated = dict(store.validation("online"))
        best3 = [validated[e["entry_id"]] for e in store.hall_of_fame("online")[:3]]
        everything = list(validated.values())
    assert len(everything) == 8
    assert (
        line
        == f"online: 3 entries validated, median validation fitness {statistics.median(best3):.3f}"
    )
    assert statistics.median(best3) != statistics.median(everything)
