"""`embevo export` of reproduce and sweep folders, typed Parquet, and `embevo.load`."""

import csv
import json
import sqlite3
import tomllib
from pathlib import Path

import numpy as np
import pytest

import embevo
from embevo.cli.main import main

pq = pytest.importorskip("pyarrow.parquet")
pa = pytest.importorskip("pyarrow")

TINY = """name = "tiny"
seed = 5
runs = 2
slots = 8
recovery_steps = 2
evaluation_steps = 3
checkpoint_every = 5
[validation]
top = 3
steps = 5
[algorithms.online]
type = "online"
[algorithms.restart]
type = "restart"
restart_after = 2
"""


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> Path:
    """A sweep folder of 2 x 1 cells over 2 seeds (4 tiny experiments), laid out as
    `embevo sweep` lays it out (its plan, then each experiment run; no report needed)."""
    from embevo.experiment import sweep as sets
    from embevo.experiment.config import validate
    from embevo.experiment.runner import execute, new_experiment

    root = tmp_path_factory.mktemp("sweep")
    out = root / "s"
    grid = {"sensor_noise": ["0", "0.05"], "algorithms.restart.restart_after": ["3"]}
    cells = sets.sweep_cells(tomllib.loads(TINY), "tiny.toml", [], grid, out)
    plan = {"kind": "sweep", "seeds": [5, 6], "margin": 0.1, "grid": grid, "cells": cells}
    sets.write_plan(out, plan)
    for task in sets.tasks_of(out, plan):
        with new_experiment(Path(task.folder), validate(task.config)) as store:
            execute(store)
    return out


def experiments(folder: Path) -> list[tuple[int, int, float, Path]]:
    """(cell, seed, sensor_noise, experiment folder) of each experiment of the sweep."""
    plan = json.loads((folder / "plan.json").read_text())
    return [
        (k, seed, cell["params"]["sensor_noise"], folder / cell["folder"] / f"seed-{seed}")
        for k, cell in enumerate(plan["cells"])
        for seed in plan["seeds"]
    ]


def test_a_sweep_exports_one_table_with_seed_and_parameters(sweep, tmp_path):
    assert main(["export", str(sweep), "--format", "csv", "--out", str(tmp_path / "t")]) == 0
    with open(tmp_path / "t" / "slots.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0])[:4] == ["seed", "cell", "sensor_noise", "algorithms.restart.restart_after"]
    expected = []
    for cell, seed, noise, folder in experiments(sweep):
        db = sqlite3.connect(folder / "results.sqlite")
        for run_id, slot, fitness in db.execute(
            "SELECT run_id, slot, fitness FROM slots ORDER BY run_id, slot"
        ):
            expected.append(
                (str(seed), str(cell), str(noise), "3", str(run_id), str(slot), repr(fitness))
            )
        db.close()
    got = [
        (r["seed"], r["cell"], r["sensor_noise"], r["algorithms.restart.restart_after"],
         r["run_id"], r["slot"], r["fitness"])
        for r in rows
    ]  # fmt: skip
    assert got == expected


def test_parquet_keeps_the_types(sweep, tmp_path):
    assert main(["export", str(sweep), "--format", "parquet", "--out", str(tmp_path / "p")]) == 0
    runs = pq.read_table(tmp_path / "p" / "runs.parquet")
    assert runs.schema.field("seed").type == pa.int64()  # the experiment's root seed
    assert runs.schema.field("run_seed").type == pa.uint64()
    assert runs.schema.field("sensor_noise").type == pa.float64()
    assert runs.schema.field("run_index").type == pa.int64()
    hall = pq.read_table(tmp_path / "p" / "hall_of_fame.parquet")
    assert hall.schema.field("genome").type == pa.list_(pa.float64())
    # the run's seeds are those the databases hold, as integers
    db = sqlite3.connect(experiments(sweep)[0][3] / "results.sqlite")
    stored = [int(s) for (s,) in db.execute("SELECT seed FROM runs ORDER BY run_id")]
    stored_genome = db.execute("SELECT genome FROM hall_of_fame ORDER BY entry_id").fetchone()[0]
    genome = np.frombuffer(stored_genome, dtype="<f8").tolist()  # its float64 bytes
    db.close()
    assert runs.column("run_seed").to_pylist()[: len(stored)] == stored
    assert hall.column("genome")[0].as_py() == genome
    # a table with no row (no swarm, so no lineage) keeps its typed columns
    lineage = pq.read_table(tmp_path / "p" / "lineage.parquet")
    assert lineage.num_rows == 0
    assert lineage.schema.field("slot").type == pa.int64()
    assert lineage.schema.field("cell").type == pa.int64()


def test_an_experiment_exports_typed_parquet(sweep, tmp_path):
    one = experiments(sweep)[0][3]
    assert main(["export", str(one), "--format", "parquet", "--out", str(tmp_path / "p")]) == 0
    runs = pq.read_table(tmp_path / "p" / "runs.parquet")
    assert runs.schema.field("seed").type == pa.uint64()
    assert runs.schema.field("swarm").type == pa.int64()  # all NULL here, still an integer
    lineage = pq.read_table(tmp_path / "p" / "lineage.parquet")
    assert lineage.num_rows == 0 and lineage.schema.field("origin").type == pa.int64()


def test_load_gives_data_frames(sweep):
    pytest.importorskip("pandas")
    tables = embevo.load(sweep)
    assert set(tables) == {"runs", "slots", "hall_of_fame", "validation", "lineage"}
    slots = tables["slots"]
    total = 0
    for *_, folder in experiments(sweep):
        db = sqlite3.connect(folder / "results.sqlite")
        total += db.execute("SELECT COUNT(*) FROM slots").fetchone()[0]
        db.close()
    assert len(slots) == total
    assert str(slots["slot"].dtype) == "Int64" and str(slots["fitness"].dtype) == "float64"
    assert sorted(slots["seed"].unique()) == [5, 6]
    assert str(tables["runs"]["swarm"].dtype) == "Int64"  # missing values, still integers
    genome = tables["hall_of_fame"]["genome"].iloc[0]
    assert len(genome) == 18 and all(isinstance(g, float) for g in genome)
    one = embevo.load(experiments(sweep)[0][3], tables=("runs",))
    assert list(one) == ["runs"] and "seed" in one["runs"] and "cell" not in one["runs"]


def test_load_names_bad_input(tmp_path):
    with pytest.raises(embevo.errors.EmbevoError, match="unknown tables"):
        embevo.load(tmp_path, tables=("nope",))
    with pytest.raises(embevo.errors.EmbevoError, match="no experiment here"):
        embevo.load(tmp_path)


def test_a_reproduce_folder_exports_its_seeds(tmp_path):
    from embevo.experiment import sweep as sets
    from embevo.experiment.config import validate
    from embevo.experiment.runner import execute, new_experiment

    config = validate(tomllib.loads(TINY)).to_dict()
    plan = {"kind": "reproduce", "seeds": [5, 6], "margin": 0.1, "grid": {},
            "cells": [{"params": {}, "folder": "", "config": config}]}  # fmt: skip
    folder = tmp_path / "r"
    sets.write_plan(folder, plan)
    task = sets.tasks_of(folder, plan)[0]  # only the first seed has run so far
    with new_experiment(Path(task.folder), validate(task.config)) as store:
        execute(store)
    assert main(["export", str(folder), "--out", str(tmp_path / "t")]) == 0
    with open(tmp_path / "t" / "runs.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0])[:3] == ["seed", "run_id", "algorithm"] and "run_seed" in rows[0]
    assert {r["seed"] for r in rows} == {"5"} and len(rows) == 4


def test_load_gives_polars_frames_when_installed(sweep):
    polars = pytest.importorskip("polars", reason="polars is not installed (optional)")
    tables = embevo.load(sweep, tables=("slots",), frames="polars")
    assert isinstance(tables["slots"], polars.DataFrame)
    assert tables["slots"].schema["slot"] == polars.Int64
