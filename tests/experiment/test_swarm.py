"""Several robots per run: shared arena, island model, mEDEA, lineages, resume, report."""

import sqlite3
from pathlib import Path

import pytest
from run_helpers import execute_until

from embevo.cli.main import main
from embevo.errors import EmbevoError
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.store import Store

SWARM = {
    "name": "swarm",
    "seed": 11,
    "arena": "field",
    "runs": 2,
    "robots": 5,
    "slots": 20,
    "recovery_steps": 5,
    "evaluation_steps": 5,
    "checkpoint_every": 5,
    "radio_range": 3.0,
    "validation": {"top": 5, "steps": 10},
    "algorithms": {
        "isolated": {"type": "restart"},
        "islands": {"type": "restart", "exchange": "island", "migration_every": 2},
        "medea": {"type": "medea"},
    },
}


def tables(folder: Path) -> dict:
    db = sqlite3.connect(folder / "results.sqlite")
    out = {
        name: db.execute(f"SELECT * FROM {name} ORDER BY 1, 2").fetchall()
        for name in ("slots", "lineage")
    }
    out["hall_of_fame"] = db.execute(  # entry ids follow the order of the writes: leave them out
        "SELECT run_id, score, evaluations, adopted_at, ended_by, genome FROM hall_of_fame ORDER BY run_id, adopted_at"
    ).fetchall()
    out["runs"] = db.execute(
        "SELECT algorithm, run_index, seed, swarm, robot, slots_done, finished FROM runs"
    ).fetchall()
    db.close()
    return out


def run(folder: Path, jobs: int = 1, stop_after: int | None = None, **changes) -> dict:
    with new_experiment(folder, validate({**SWARM, **changes})) as store:
        execute_until(store, jobs=jobs, stop_after=stop_after)
    return tables(folder)


def test_swarm_results_do_not_depend_on_jobs_and_survive_a_resume(tmp_path):
    reference = run(tmp_path / "one")
    assert run(tmp_path / "two", jobs=2) == reference
    assert run(tmp_path / "spaced", checkpoint_every=7) == reference
    partial = run(tmp_path / "cut", stop_after=3)
    assert 0 < sum(r[5] for r in partial["runs"]) < 30 * 20
    # in a swarm, every robot has reached the same slot: they are saved together
    by_swarm = {}
    for algorithm, _, _, swarm, _, done, _ in partial["runs"]:
        by_swarm.setdefault((algorithm, swarm), set()).add(done)
    assert all(len(done) == 1 for done in by_swarm.values())
    with Store(tmp_path / "cut") as store:
        execute(store)
    assert tables(tmp_path / "cut") == reference


def test_swarm_exchanges_and_lineages(tmp_path):
    out = run(tmp_path / "x")
    runs = {i + 1: r for i, r in enumerate(out["runs"])}
    kinds = {}
    for run_id, _, kind, *_ in out["slots"]:
        kinds.setdefault(runs[run_id][0], set()).add(kind)
    assert "migrant" in kinds["islands"] and "migrant" not in kinds["isolated"]
    assert kinds["medea"] <= {"initial", "lifetime", "inactive"}
    lineages = {}
    for run_id, _, origin in out["lineage"]:
        lineages.setdefault(runs[run_id][0], set()).add((runs[run_id][4], origin))
    # isolated robots only ever run their own lineage; exchanging ones also run others'
    assert all(robot == origin for robot, origin in lineages["isolated"])
    assert any(
        robot != origin and origin >= 0 for robot, origin in lineages["islands"] | lineages["medea"]
    )
    assert {r[3] for r in out["runs"]} == {0, 1} and {r[4] for r in out["runs"]} == set(range(5))


def test_report_compares_every_algorithm(tmp_path):
    folder = tmp_path / "r"
    run(folder)
    assert main(["report", str(folder)]) == 0
    text = (folder / "report.md").read_text()
    for label in ("isolated", "islands", "medea"):
        assert f"| {label} |" in text
        assert (folder / f"lineages-{label}.png").stat().st_size > 1000
    assert (folder / "mean-champion-fitness.png").exists()


@pytest.mark.parametrize(
    "change,match",
    [
        ({"robots": 1}, "mEDEA needs robots >= 2"),
        (
            {"algorithms": {"m": {"type": "medea", "exchange": "island"}}},
            "exchange = 'island' needs",
        ),
        (
            {"algorithms": {"m": {"type": "restart", "exchange": "gossip"}}},
            "key 'algorithms.m.exchange' must be one of",
        ),
        ({"start": "1"}, "several robots start at random"),
    ],
)
def test_swarm_config_errors(tmp_path, change, match):
    with pytest.raises(EmbevoError, match=match):
        config = validate({**SWARM, **change})
        new_experiment(tmp_path / "e", config)
