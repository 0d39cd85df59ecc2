"""`embevo report` on a swarm says when a swarm died out, and counts in plain words."""

from embevo.analysis.compare import build_comparison, comparison_markdown
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment

DEAF = {  # a radio so short that no mEDEA robot ever hears another: every swarm dies
    "name": "deaf",
    "seed": 4,
    "arena": "field",
    "runs": 2,
    "robots": 3,
    "slots": 10,
    "recovery_steps": 2,
    "evaluation_steps": 2,
    "radio_range": 0.01,
    "validation": {"top": 2, "steps": 5},
    "algorithms": {"isolated": {"type": "restart"}, "medea": {"type": "medea"}},
}


def test_extinct_swarms_are_reported(tmp_path):
    with new_experiment(tmp_path / "x", validate(DEAF)) as store:
        execute(store)
        report = build_comparison(store)
    medea, isolated = report["algorithms"]["medea"], report["algorithms"]["isolated"]
    assert medea["extinct_swarms"] == 2 and medea["final_active_share"] == 0.0
    assert medea["final_mean_champion_fitness"] is None  # no active robot to average
    assert isolated["extinct_swarms"] == 0 and isolated["final_active_share"] == 1.0
    text = comparison_markdown(report, [])
    assert "Warning: medea's swarms are dying out" in text
    assert "Warning: isolated" not in text
    assert "2 runs x 10 slots per algorithm, 3 robots per run" in text
    assert report["algorithms"]["medea"]["runs"] == 2  # counted in the database
    report["algorithms"]["medea"]["runs"] = 5  # e.g. a HIL folder holding more runs
    assert "runs (isolated 2, medea 5) x 10 slots" in comparison_markdown(report, [])
