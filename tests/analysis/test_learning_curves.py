"""Learning curves: the reduced series are the means of the slots' own values, the
quartiles are across runs (swarms in a swarm experiment, runs of every seed across seeds)."""

import warnings

import numpy as np
import pytest

from embevo.analysis.learning_curves import (
    algorithm_curves,
    experiment_curves,
    experiment_figure,
    fitness_label,
    pooled,
    quartiles,
    seeds_figure,
)
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.store import Store

SMALL = {
    "name": "curves",
    "seed": 3,
    "runs": 4,
    "slots": 30,
    "recovery_steps": 2,
    "evaluation_steps": 5,
    "validation": {"top": 2, "steps": 5},
    "algorithms": {
        "online": {"type": "online"},
        "restart": {"type": "restart", "restart_after": 2, "hall_of_fame_size": 6},
    },
}


def run(folder, **changes):
    with new_experiment(folder, validate({**SMALL, **changes})) as store:
        execute(store)
    return folder


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    return run(tmp_path_factory.mktemp("curves") / "x")


def slot_table(store, label):
    """{run_id: rows (slot, champion, sigma, crowned)} read row by row."""
    out = {}
    for r in store.runs():
        if r["algorithm"] == label:
            rows = store.db.execute(
                "SELECT slot, champion_fitness, sigma, event IN ('initial', 'adopted')"
                " FROM slots WHERE run_id = ? ORDER BY slot",
                (r["run_id"],),
            ).fetchall()
            out[r["run_id"]] = np.array(rows, dtype=float)
    return out


@pytest.mark.parametrize("bins", [1000, 6])  # every slot kept; 6 bins of 5 slots
def test_curves_are_the_slots_values_at_each_bins_end(small, bins):
    with Store(small) as store:
        for label, cap in (("online", None), ("restart", 6)):
            curves = algorithm_curves(store.db, label, slots=30, hall_cap=cap, bins=bins)
            table = slot_table(store, label)
            assert curves.unit == "run" and curves.champion.shape[0] == len(table)
            ends = curves.slots.astype(int)
            assert ends[-1] == 29 and (len(ends) == 30) == (bins == 1000)
            width = 30 // len(ends)
            assert list(ends) == list(range(width - 1, 30, width))
            for k, rows in enumerate(table.values()):
                cells = rows.reshape(len(ends), width, 4)  # the bins' slots
                with np.errstate(all="ignore"), warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)  # a bin with no champion
                    np.testing.assert_allclose(
                        curves.champion[k], np.nanmean(cells[..., 1], axis=1)
                    )
                np.testing.assert_allclose(curves.sigma[k], cells[..., 2].mean(axis=1))
                crowned = np.cumsum(rows[:, 3])[ends]
                np.testing.assert_array_equal(curves.hall[k], np.minimum(crowned, cap or 1e9))
            # the last point is the hall of fame each run keeps
            sizes = {}
            for entry in store.hall_of_fame(label):
                sizes[entry["run_id"]] = sizes.get(entry["run_id"], 0) + 1
            assert list(curves.hall[:, -1]) == [sizes.get(r, 0) for r in table]


def test_quartiles_are_across_runs():
    values = np.array([[1.0, np.nan], [2.0, 5.0], [3.0, np.nan], [10.0, np.nan]])
    low, mid, high = quartiles(values)
    assert (low[0], mid[0], high[0]) == tuple(np.percentile([1, 2, 3, 10], [25, 50, 75]))
    assert (low[1], mid[1], high[1]) == (5.0, 5.0, 5.0)  # one run there: its value


def test_quartiles_are_numpys_nanpercentile_bin_by_bin():
    """Bins grouped by their count of values give the very numbers of `np.nanpercentile`."""
    rng = np.random.default_rng(3)
    for trial in range(40):
        values = np.round(rng.normal(size=(rng.integers(1, 30), 50)) * 100, trial % 3)
        values[rng.random(values.shape) < rng.random() * 0.7] = np.nan
        values[:, trial % 50] = np.nan  # a bin without values: NaN
        got = np.array(quartiles(values))
        want = np.full_like(got, np.nan)
        some = ~np.isnan(values).all(axis=0)
        want[:, some] = np.nanpercentile(values[:, some], [25, 50, 75], axis=0)
        assert np.array_equal(got, want, equal_nan=True)


def test_a_swarm_is_one_unit_its_robots_mean_and_its_halls_sum(tmp_path):
    folder = run(
        tmp_path / "s", arena="field", runs=2, robots=3, slots=12,
        algorithms={"restart": {"type": "restart", "restart_after": 2}},
    )  # fmt: skip
    with Store(folder) as store:
        robots = algorithm_curves(store.db, "restart", slots=12)
        swarm_of = [r["swarm"] for r in store.runs()]
        store.db.execute("UPDATE runs SET swarm = NULL")  # the same rows, read as runs
        per_run = algorithm_curves(store.db, "restart", slots=12)
    assert robots.unit == "swarm" and robots.champion.shape == (2, 12)
    for g in (0, 1):
        mine = np.array(swarm_of) == g
        # a robot between a restart and its next champion has none: the others' mean
        np.testing.assert_allclose(robots.champion[g], np.nanmean(per_run.champion[mine], axis=0))
        np.testing.assert_allclose(robots.sigma[g], per_run.sigma[mine].mean(axis=0))
        np.testing.assert_array_equal(robots.hall[g], per_run.hall[mine].sum(axis=0))


def test_across_seeds_the_units_are_every_seeds_runs(small, tmp_path):
    other = run(tmp_path / "y", seed=4)
    with Store(small) as a, Store(other) as b:
        both = pooled([experiment_curves(a)["online"], experiment_curves(b)["online"]])
        first = experiment_curves(a)["online"]
    assert both.champion.shape == (8, 30)
    np.testing.assert_array_equal(both.champion[:4], first.champion)
    path = seeds_figure({3: small, 4: other}, tmp_path / "learning-curves-seeds.png")
    assert path.stat().st_size > 10_000


def test_plot_draws_the_learning_curves_with_a_labelled_fitness_axis(small, tmp_path):
    with Store(small) as store:
        path = experiment_figure(store, tmp_path)
        label = fitness_label(store.config())
    assert path == tmp_path / "learning-curves.png" and path.stat().st_size > 10_000
    assert "sum over 5 scored steps, max 5" in label


def test_a_database_with_no_slot_has_no_curves(tmp_path):
    with new_experiment(tmp_path / "e", validate(SMALL)) as store:
        assert algorithm_curves(store.db, "online", slots=30) is None
        assert experiment_curves(store) == {}
