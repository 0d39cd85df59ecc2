"""Reports of long runs: the reigns computed in SQL and the dynamics figure drawn from a
reduction give what the row-by-row Python computation and the full figure give."""

import random
import sqlite3

import numpy as np
import pytest
from PIL import Image

from embevo.analysis import series as series_module
from embevo.analysis.plots import dynamics_figure
from embevo.analysis.reigns import longest_reign, longest_reign_of_run, longest_reign_run
from embevo.analysis.series import LEVELS, bin_width, dynamics_series
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.schema import SCHEMA as _SCHEMA

EXPERIMENT = {
    "name": "long-report",
    "seed": 11,
    "runs": 2,
    "slots": 2400,
    "recovery_steps": 2,
    "evaluation_steps": 3,
    "validation": {"top": 4, "steps": 5},
    "algorithms": {
        "online": {"type": "online"},
        "restart": {"type": "restart", "restart_after": 3},
    },
}


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    folder = tmp_path_factory.mktemp("long") / "x"
    with new_experiment(folder, validate(EXPERIMENT)) as store:
        execute(store)
    return folder


def random_rows(rng: random.Random, run_id: int, slots: int) -> list[tuple]:
    """Slot rows as an online or restart algorithm writes them (an 'initial' first, and
    after each 'restart'), with a random champion fitness (None before the first)."""
    rows, reevaluations, champion, fresh = [], 0, None, True
    for slot in range(slots):
        if fresh:
            event, fresh = "initial", False
        else:
            event = rng.choice(["adopted", "rejected", "reevaluated", "reevaluated", "restart"])
        kind = {"initial": "initial", "reevaluated": "reevaluation", "restart": "reevaluation"}
        if event in ("initial", "adopted"):
            reevaluations, champion = 0, rng.random()
        elif event in ("reevaluated", "restart"):
            reevaluations += 1
        fresh = event == "restart"
        fitness = rng.random()
        rows.append(
            (
                run_id,
                slot,
                kind.get(event, "challenger"),
                fitness,
                event,
                champion,
                1.0,
                reevaluations,
            )
        )
    return rows


def database(runs: dict[int, list[tuple]]) -> sqlite3.Connection:
    db = sqlite3.connect(":memory:")
    db.executescript(_SCHEMA)
    for rows in runs.values():
        db.executemany("INSERT INTO slots VALUES (?,?,?,?,?,?,?,?)", rows)
    return db


def test_the_longest_reign_in_sql_is_the_python_one_on_random_runs():
    rng = random.Random(2009)
    runs = {run_id: random_rows(rng, run_id, rng.randint(1, 60)) for run_id in range(1, 400)}
    runs[400] = [(400, 0, "initial", 1.0, "initial", 1.0, 1.0, 0)]  # a reign of one slot
    runs[401] = [  # two reigns of equal length: the earlier one
        (401, s, "initial", 1.0, e, 1.0, 1.0, 0)
        for s, e in enumerate(["initial", "rejected", "adopted", "rejected"])
    ]
    db = database(runs)
    for run_id, rows in runs.items():
        assert longest_reign_of_run(db, run_id) == longest_reign(rows), rows
    assert longest_reign_of_run(db, 401).start == 0
    assert longest_reign_of_run(db, 999) is None  # no rows: no reign


def test_the_longest_reign_of_an_medea_robot_is_its_first_active_slot():
    rows = [
        (1, 0, "inactive", 0.0, "inactive", None, 1.0, 0),
        (1, 1, "inactive", 0.0, "inactive", None, 1.0, 0),
        (1, 2, "lifetime", 1.0, "adopted", 1.0, 1.0, 0),
        (1, 3, "lifetime", 1.0, "adopted", 1.0, 1.0, 0),
    ]
    asleep = [(2, s, "inactive", 0.0, "inactive", None, 1.0, 0) for s in range(3)]
    db = database({1: rows, 2: asleep})
    assert longest_reign_of_run(db, 1) == longest_reign(rows)
    assert longest_reign_of_run(db, 2) is None is longest_reign(asleep)


def test_report_reigns_are_those_of_the_slot_rows(experiment):
    from embevo.experiment.store import Store

    with Store(experiment) as store:
        for label in EXPERIMENT["algorithms"]:
            found = [
                (longest_reign(store.slot_rows(r["run_id"])), r["run_id"])
                for r in store.runs()
                if r["algorithm"] == label
            ]
            best = max(found, key=lambda f: (f[0].slots, -f[1]))
            assert longest_reign_run(store, label) == best
            ids = store.hall_of_fame_ids(label, top=3)
            assert ids == [e["entry_id"] for e in store.hall_of_fame(label, top=3)]


def full_series(rows: list[tuple], width: int) -> dict:
    """What `dynamics_series` should keep, computed bin by bin from every row."""
    out = {"slots": [], "champion": [], "levels": [], "ticks": [], "edges": []}
    for lo in range(0, len(rows), width):
        part = rows[lo : lo + width]
        champion = [np.nan if r[5] is None else r[5] for r in part]
        masked = np.array([np.inf if np.isnan(c) else c for c in champion])
        low = int(np.argmin(masked))
        high = int(np.argmax(np.where(np.isinf(masked), -np.inf, masked)))
        for k in sorted({0, low, high, len(part) - 1}):
            out["slots"].append(part[k][1])
            out["champion"].append(champion[k])
        depths = sorted((r[7] for r in part), reverse=True)
        out["levels"].append(
            [depths[max(0, int(np.ceil(k / LEVELS * len(part))) - 1)] for k in range(LEVELS + 1)]
        )
        new = [r[1] for r in part if r[4] in ("initial", "adopted")]
        out["ticks"] += new[:1]
        out["edges"].append(part[0][1] - 0.5)
    out["edges"].append(rows[-1][1] + 0.5)
    return out


@pytest.mark.parametrize("width", [1, 7])
@pytest.mark.parametrize("chunk_rows", [5, 65536])
def test_the_reduced_series_is_the_row_by_row_one(width, chunk_rows, monkeypatch):
    monkeypatch.setattr(series_module, "CHUNK_ROWS", chunk_rows)
    rows = random_rows(random.Random(width), 1, 500)
    rows[0] = rows[0][:5] + (None,) + rows[0][6:]  # no champion yet at slot 0
    bins = 500 if width == 1 else -(-500 // width)
    assert bin_width(500, bins) == width
    got = dynamics_series(database({1: rows}), 1, bins=bins)
    expected = full_series(rows, width)
    assert got.width == width
    assert got.slots.tolist() == expected["slots"]
    np.testing.assert_array_equal(got.champion, expected["champion"])
    assert got.bar_depths.tolist() == expected["levels"]
    assert got.new_champions.tolist() == expected["ticks"]
    assert got.bar_edges.tolist() == expected["edges"]
    if width == 1:  # a short run keeps every slot: its figure is drawn from the rows
        assert got.slots.tolist() == [r[1] for r in rows]
        assert got.bar_depths[:, 0].tolist() == [r[7] for r in rows]


def grey(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("L"), dtype=float)


def test_the_reduced_dynamics_figure_looks_like_the_full_one(experiment, tmp_path, monkeypatch):
    """Drawn from every slot, or from bins of 3 slots (about one pixel column each), the
    figure differs by under 2% of the grey scale on average."""
    from embevo.experiment.store import Store

    with Store(experiment) as store:
        for label in EXPERIMENT["algorithms"]:
            full = dynamics_figure(store, label, tmp_path / f"full-{label}.png")
            monkeypatch.setattr(series_module, "BINS", EXPERIMENT["slots"] // 3)
            reduced = dynamics_figure(store, label, tmp_path / f"reduced-{label}.png")
            monkeypatch.undo()
            difference = np.abs(grey(full) - grey(reduced))
            assert 0 < difference.mean() < 0.02 * 255


def test_lineage_shares_are_those_of_the_slot_rows(tmp_path):
    from embevo.analysis.series import lineage_shares

    swarm = {
        **EXPERIMENT,
        "arena": "field",
        "runs": 1,
        "robots": 4,
        "slots": 60,
        "radio_range": 50.0,
        "algorithms": {"medea": {"type": "medea"}},
    }
    with new_experiment(tmp_path / "s", validate(swarm)) as store:
        execute(store)
        run_ids = [r["run_id"] for r in store.runs() if r["swarm"] == 0]
        origins = np.array([[o for _, o in store.lineage_rows(i)] for i in run_ids])
        full = np.array([(origins == k).mean(axis=0) for k in range(4)] + [(origins < 0).mean(0)])
        slots, shares = lineage_shares(store.db, run_ids)
        assert slots.tolist() == list(range(60))
        assert np.array_equal(shares, full)  # a short run: every slot, the same floats
        slots, shares = lineage_shares(store.db, run_ids, bins=20)  # bins of 3 slots
        assert slots.tolist() == list(range(0, 60, 3))
        np.testing.assert_allclose(shares, full.reshape(5, 20, 3).mean(axis=2))
        assert (origins < 0).any() or len(set(origins.ravel())) > 1  # something to count
