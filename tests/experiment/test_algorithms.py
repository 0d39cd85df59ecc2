"""Algorithms from outside the core: a user's class from a module, CMA-ES and nevergrad."""

import re
import sqlite3
import sys
import textwrap

import numpy as np
import pytest

import user_fitnesses
from embevo.cli.main import main
from embevo.errors import EmbevoError
from embevo.experiment.algorithms import External, rebuild
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.schema import decode_genome

HILL = '''
import random


class Hill:
    """A hill climber of the protocol: keyword constructor, ask(), tell() -> event."""

    def __init__(self, *, n_genes, seed, step=0.5):
        self.rng = random.Random(seed)
        self.step = step
        self.best = [self.rng.uniform(-4, 4) for _ in range(n_genes)]
        self.best_fitness = None
        self.candidate = None
        self.count = 0

    def ask(self):
        if self.best_fitness is None or self.count % 4 == 3:
            self.candidate = list(self.best)
        else:
            self.candidate = [g + self.rng.gauss(0, self.step) for g in self.best]
        return self.candidate

    def tell(self, fitness):
        self.count += 1
        if self.best_fitness is None:
            self.best_fitness = fitness
            return "initial"
        if self.candidate == self.best:
            self.best_fitness = fitness
            return "reevaluated"
        if fitness > self.best_fitness:
            self.best, self.best_fitness = self.candidate, fitness
            return "adopted"
        return "rejected"


class Saving(Hill):
    """The same, checkpointing itself."""

    def state_dict(self):
        return {"rng": repr(self.rng.getstate()), "step": self.step, "best": self.best,
                "best_fitness": self.best_fitness, "count": self.count}

    @classmethod
    def from_state_dict(cls, state):
        import ast

        self = cls(n_genes=len(state["best"]), seed=0, step=state["step"])
        self.rng.setstate(ast.literal_eval(state["rng"]))
        self.best, self.best_fitness, self.count = state["best"], state["best_fitness"], state["count"]
        return self


class Moody(Hill):
    """Not deterministic for its seed: it cannot be replayed."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        import os

        self.rng.seed(os.urandom(8))


class Short(Hill):
    def ask(self):
        return super().ask()[:-1]


class Wordy(Hill):
    def ask(self):
        return ["a"] * len(super().ask())


class Strange(Hill):
    def tell(self, fitness):
        super().tell(fitness)
        return "better"


class Eager(Hill):
    def tell(self, fitness):
        return "reevaluated"


class Broken(Hill):
    def ask(self):
        return 1 / 0


class NoTell:
    def __init__(self, *, n_genes, seed):
        pass

    def ask(self):
        return []
'''

BASE = {
    "name": "ext",
    "seed": 3,
    "runs": 2,
    "slots": 16,
    "recovery_steps": 4,
    "evaluation_steps": 4,
    "checkpoint_every": 5,
    "validation": {"top": 2, "steps": 4},
}


@pytest.fixture
def user_module(tmp_path, monkeypatch):
    """A module `user_algos` in the current folder, named as a plugin folder (as
    `--plugins .` or EMBEVO_PLUGINS does: the working folder is never searched unasked)."""
    (tmp_path / "user_algos.py").write_text(HILL)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("EMBEVO_PLUGINS", str(tmp_path))
    yield "user_algos"
    sys.modules.pop("user_algos", None)


def _rows(folder):
    db = sqlite3.connect(folder / "results.sqlite")
    slots = db.execute(
        "SELECT r.algorithm, s.* FROM slots s JOIN runs r USING (run_id) ORDER BY run_id, slot"
    ).fetchall()
    hall = db.execute(
        "SELECT run_id, score, evaluations, adopted_at, ended_by, genome FROM hall_of_fame"
        " ORDER BY run_id, adopted_at"
    ).fetchall()
    db.close()
    return slots, hall


def _run(folder, jobs=1, **changes):
    with new_experiment(folder, validate({**BASE, **changes})) as store:
        execute(store, jobs=jobs)
    return _rows(folder)


def test_a_user_algorithm_runs_in_embevo_run(tmp_path, user_module):
    (tmp_path / "c.toml").write_text(
        textwrap.dedent(
            """
            name = "user"
            runs = 2
            slots = 14
            recovery_steps = 4
            evaluation_steps = 4
            checkpoint_every = 4
            [algorithms.hill]
            type = "user_algos:Hill"
            step = 0.3
            """
        )
    )
    assert main(["run", "c.toml", "--out", "out", "--quiet"]) == 0
    slots, hall = _rows(tmp_path / "out")
    assert len(slots) == 2 * 14
    events = [row[5] for row in slots]
    assert {"initial", "reevaluated"} <= set(events)
    # The hall of fame is derived from the events: one reign per "initial" or "adopted".
    assert len(hall) == sum(e in ("initial", "adopted") for e in events)
    for run_id in (1, 2):
        reigns = [h for h in hall if h[0] == run_id]
        run_slots = [r for r in slots if r[1] == run_id]
        for k, reign in enumerate(reigns):
            end = reigns[k + 1][3] if k + 1 < len(reigns) else 14
            during = [r for r in run_slots if reign[3] <= r[2] < end]
            scored = [r[4] for r in during if r[5] in ("initial", "adopted", "reevaluated")]
            assert reign[2] == len(scored) and reign[1] == pytest.approx(sum(scored))
        assert reigns[-1][4] == "end"


def test_a_user_algorithm_resumes_by_replay_or_its_own_state(user_module):
    for name in ("Hill", "Saving"):
        whole = External(f"user_algos:{name}", {"step": 0.4}, n_genes=5, seed=9, slots=30)
        part = External(f"user_algos:{name}", {"step": 0.4}, n_genes=5, seed=9, slots=30)
        for slot in range(30):
            if slot in (7, 20):
                part = rebuild(part.state_dict())
            g1, g2 = whole.ask(), part.ask()
            assert g1 == g2
            fitness = -float(np.sum(np.square(g1)))
            assert whole.tell(fitness) == part.tell(fitness)
        assert whole.hall_of_fame == part.hall_of_fame
        assert ("replay" in whole.state_dict()) == (name == "Hill")


def test_resume_of_a_class_not_deterministic_for_its_seed_is_refused(user_module):
    algo = External("user_algos:Moody", {}, n_genes=3, seed=1, slots=10)
    for _ in range(4):
        algo.ask()
        algo.tell(0.5)
    with pytest.raises(EmbevoError, match="cannot resume.*not deterministic for its seed"):
        rebuild(algo.state_dict())


@pytest.mark.parametrize(
    "name, message",
    [
        ("Short", r"ask\(\) returned list of shape \(17,\); expected a sequence of 18 floats"),
        ("Wordy", r"ask\(\) returned list; expected a sequence of 18 floats"),
        ("Strange", r"tell\(\) returned 'better'; expected one of initial, adopted"),
        ("Eager", r"tell\(\) returned 'reevaluated' at slot 0 but no champion reigns"),
        ("Broken", r"ask\(\) raised ZeroDivisionError: division by zero \(at user_algos.py:\d+\)"),
    ],
)
def test_protocol_violations_are_named(tmp_path, user_module, capsys, name, message):
    (tmp_path / "c.toml").write_text(
        f'runs = 1\nslots = 3\n[algorithms.x]\ntype = "user_algos:{name}"\n'
    )
    assert main(["run", "c.toml", "--out", "out", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"algorithm 'user_algos:{name}': " in err
    assert re.search(message, err), err


@pytest.mark.parametrize(
    "table, message",
    [
        ('type = "user_algos:NoTell"', r"NoTell has no tell\(\)"),
        ('type = "user_algos:Nothing"', "module 'user_algos' has no 'Nothing'"),
        ('type = "no_such_module:Algo"', "no module named 'no_such_module'"),
        ('type = "user_algos:Hill"\nstpe = 1', r"Hill\(n_genes, seed, stpe\) refused its keys"),
        ('type = "cma-es"\nsigma0 = -1', "sigma0 must be a number > 0"),
        ('type = "cma-es"\nCMA_bogus = 1', "unknown key 'CMA_bogus'"),
        ('type = "nevergrad"\noptimizer = "OnePlusTwo"', "'OnePlusTwo' is not a nevergrad"),
        ('type = "nevergrad"\nbudget = 5', "'budget' is the run's slots"),
        ('type = "cma-es"\nexchange = "island"', "needs an algorithm that takes proposals"),
    ],
)
def test_bad_tables_are_refused_before_anything_is_written(
    tmp_path, user_module, capsys, table, message
):
    pytest.importorskip("cma")
    pytest.importorskip("nevergrad")
    (tmp_path / "c.toml").write_text(f"runs = 1\nslots = 3\n[algorithms.x]\n{table}\n")
    assert main(["run", "c.toml", "--out", "out"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "c.toml: [algorithms.x]" in err, err
    assert re.search(message, err), err
    assert not (tmp_path / "out").exists()


def test_a_missing_peer_package_is_refused_with_the_install_command(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "cma", None)  # import cma raises ImportError
    with pytest.raises(
        EmbevoError, match=r"needs the package 'cma'.*pip install 'embevo\[peers\]'"
    ):
        validate({**BASE, "algorithms": {"c": {"type": "cma-es"}}})


PEERS = {
    "cma": {"type": "cma-es", "popsize": 4},
    "ng": {"type": "nevergrad", "optimizer": "OnePlusOne"},
    "ngopt": {"type": "nevergrad", "optimizer": "NGOpt"},  # not picklable: replayed
}


def test_peers_are_deterministic_and_equal_across_jobs_and_checkpoints(tmp_path):
    pytest.importorskip("cma")
    pytest.importorskip("nevergrad")
    one = _run(tmp_path / "one", algorithms=PEERS)
    again = _run(tmp_path / "again", algorithms=PEERS)
    two = _run(tmp_path / "two", jobs=2, algorithms=PEERS)
    spaced = _run(tmp_path / "spaced", algorithms=PEERS, checkpoint_every=16)
    assert one == again == two == spaced
    slots, hall = one
    assert len(slots) == 3 * 2 * 16
    by_label = {}
    for row in slots:
        by_label.setdefault(row[0], []).append(row)
    for label, rows in by_label.items():
        events = [r[5] for r in rows]
        assert events.count("initial") == 2, label  # one per run
        assert set(events) <= {"initial", "adopted", "rejected"}
    assert all(r[7] > 0 for r in by_label["cma"])  # pycma's sigma is recorded
    # Each run's two seeds differ: so do its genomes.
    assert hall[0][5] != [h for h in hall if h[0] == 2][0][5]


def test_cma_generation_spans_popsize_slots():
    pytest.importorskip("cma")
    algo = External("cma-es", {"popsize": 5, "sigma0": 0.5}, n_genes=4, seed=2, slots=20)
    sigmas = []
    for _ in range(15):
        algo.ask()
        algo.tell(1.0)
        sigmas.append(algo.sigma)
    # pycma updates its step size once per generation: after slots 5, 10, 15.
    changes = [k for k in range(1, 15) if sigmas[k] != sigmas[k - 1]]
    assert changes == [4, 9, 14]


def test_a_user_algorithm_fitness_and_controller_in_one_embevo_run(tmp_path, user_module):
    # the fitness `distance` of tests/user_fitnesses.py (test_controllers runs it too)
    (tmp_path / f"{user_fitnesses.NAME}.py").write_text(user_fitnesses.SOURCE)
    (tmp_path / "c.toml").write_text(
        textwrap.dedent(
            """
            runs = 2
            slots = 6
            recovery_steps = 3
            evaluation_steps = 4
            controller = "elman"
            fitness = "my_fitnesses:distance"
            [validation]
            top = 2
            steps = 5
            [algorithms.hill]
            type = "user_algos:Hill"
            [algorithms.online]
            type = "online"
            """
        )
    )
    try:
        assert main(["run", "c.toml", "--out", "out", "--quiet"]) == 0
        assert main(["validate", "out", "--quiet"]) == 0
    finally:
        sys.modules.pop(user_fitnesses.NAME, None)
    db = sqlite3.connect(tmp_path / "out" / "results.sqlite")
    genomes = [decode_genome(g) for (g,) in db.execute("SELECT genome FROM hall_of_fame")]
    fitness = [f for (f,) in db.execute("SELECT fitness FROM slots")]
    validated = db.execute("SELECT COUNT(*) FROM validation").fetchone()[0]
    db.close()
    assert genomes and {len(g) for g in genomes} == {6 * (8 + 6 + 1) + 2 * (6 + 1)}  # Elman 8-6-2
    # Distances from the evaluation's start: at most 4 steps of v_max dt (0.02 m) away.
    assert len(fitness) == 2 * 2 * 6 and all(
        0.0 <= f <= 0.02 * (1 + 2 + 3 + 4) + 1e-9 for f in fitness
    )
    assert max(fitness) > 0.0 and validated > 0


@pytest.mark.parametrize(
    ("controller", "hidden", "n_genes"), [("mlp", [8, 8], 162), ("elman", [6], 104)]
)
def test_mlp_and_elman_runs_are_equal_across_jobs(tmp_path, controller, hidden, n_genes):
    changes = {
        "controller": controller,
        "hidden": hidden,
        "runs": 3,
        "motor_noise": 0.05,
        "algorithms": {"online": {"type": "online"}, "restart": {"type": "restart"}},
    }
    one = _run(tmp_path / "one", **changes)
    two = _run(tmp_path / "two", jobs=2, **changes)
    assert one == two
    slots, hall = one
    assert len(slots) == 2 * 3 * 16 and any(row[4] > 0 for row in slots)
    assert {len(decode_genome(h[5])) for h in hall} == {n_genes}
