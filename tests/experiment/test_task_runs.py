"""Tasks by name in experiments: the `task` key, a user's task class, determinism across
--jobs and a resume for each task, validation and reports that name the task, the envs."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from run_helpers import execute_until, results

from embevo.analysis.compare import build_comparison, comparison_markdown
from embevo.cli.main import main
from embevo.errors import EmbevoError
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.store import Store
from embevo.experiment.validate import validate_experiment
from embevo.parameters import BUILTIN_TASKS
from embevo.sim.arena import load_arena
from embevo.sim.robot import get_robot
from embevo.sim.tasks import get_task

ROOT = Path(__file__).resolve().parents[2]
# A user's task: the example of docs/tasks.md (the front ray's reading at each scored step,
# in the `field`), and one that lacks its reward.
DOC_EXAMPLE = re.search(
    r"```python\n(# my_tasks.py.*?)```", (ROOT / "docs" / "tasks.md").read_text(), re.S
)
TASK_MODULE = (
    DOC_EXAMPLE.group(1)
    + """

class NoReward(Task):
    name = "no-reward"
    fitness_name = "nothing"


class Attribute(Task):  # the reward as a class attribute (docs/sim.md's way)
    name = "attribute"
    fitness_name = "the front ray's reading summed over the evaluation steps"
    reward = clear_ahead


class NotCompiled(Task):  # a plain function
    name = "not-compiled"
    fitness_name = "nothing"
    reward = staticmethod(lambda state, i, step: 0.0)
"""
)
SMALL = {
    "name": "tasks",
    "seed": 4,
    "runs": 2,
    "slots": 9,
    "recovery_steps": 3,
    "evaluation_steps": 6,
    "checkpoint_every": 3,
    "validation": {"top": 3, "steps": 8},
    "algorithms": {"online": {"type": "online"}, "restart": {"type": "restart"}},
}


@pytest.fixture(scope="module")
def plugin_dir(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("plugins")
    (folder / "clear_task.py").write_text(TASK_MODULE)
    return folder


@pytest.fixture
def plugins(plugin_dir, monkeypatch) -> Path:
    monkeypatch.setenv("EMBEVO_PLUGINS", str(plugin_dir))
    return plugin_dir


def run(folder: Path, config, jobs: int = 1, stop_after: int | None = None) -> dict:
    with new_experiment(folder, config) as store:
        execute_until(store, jobs=jobs, stop_after=stop_after)
    return results(folder)


@pytest.mark.parametrize(
    "value, expected",
    [
        ("swim", "key 'task' must be one of ['avoid', 'forage', 'phototaxis', 'explore'] or"),
        ("a:b:c", "or 'module:Class', got 'a:b:c'"),
        (":Forage", "or 'module:Class', got ':Forage'"),
        (3, "key 'task' must be str, got 3"),
    ],
)
def test_a_bad_task_is_refused_in_one_line_naming_the_key_and_the_choices(value, expected):
    with pytest.raises(EmbevoError) as error:
        validate({**SMALL, "task": value})
    assert expected in str(error.value) and "\n" not in str(error.value)


def test_a_fitness_of_ones_own_goes_with_the_task_avoid_only():
    with pytest.raises(EmbevoError, match="key 'fitness' .* replaces the fitness of the task"):
        validate({**SMALL, "task": "forage", "fitness": "my_fitness:score"})


def test_the_task_avoid_is_the_default_and_its_arena_and_robot(tmp_path):
    default, named = validate(SMALL), validate({**SMALL, "task": "avoid"})
    assert default.to_dict() == named.to_dict()
    assert (default["task"], default["arena"], default["robot"]) == ("avoid", "maze", "paper-sim")


def test_a_users_task_runs_with_its_arena_and_is_resumed_alike(plugins, tmp_path):
    config = validate({**SMALL, "task": "clear_task:ClearAhead"})
    assert (config["arena"], config["robot"]) == ("field", "paper-sim")  # the task's
    assert validate({**SMALL, "task": "clear_task:ClearAhead", "arena": "maze"})["arena"] == "maze"
    reference = run(tmp_path / "one", config)
    assert run(tmp_path / "two", config, jobs=2) == reference
    assert run(tmp_path / "cut", config, stop_after=2)["slots"] != reference["slots"]
    with Store(tmp_path / "cut") as store:
        execute(store)
    assert results(tmp_path / "cut") == reference
    fitness = np.array([row[3] for row in reference["slots"]])
    assert np.all((fitness >= 0.0) & (fitness <= 6.0))  # 6 steps of a reading in [0, 1]
    avoid = run(tmp_path / "avoid", validate({**SMALL, "arena": "field"}))
    assert avoid["slots"] != reference["slots"]  # the task's reward scored, not the paper's


def test_a_users_task_is_imported_only_from_a_folder_named(
    plugin_dir, tmp_path, capsys, monkeypatch
):
    monkeypatch.delitem(sys.modules, "clear_task", raising=False)  # imported by a test above
    config = tmp_path / "c.toml"
    config.write_text(
        'name = "c"\ntask = "clear_task:ClearAhead"\nruns = 1\nslots = 2\n'
        'recovery_steps = 1\nevaluation_steps = 2\n[algorithms.online]\ntype = "online"\n'
    )
    assert main(["run", str(config), "--out", str(tmp_path / "refused"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "key 'task'" in err and "no module named 'clear_task'" in err and "\n" not in err
    assert not (tmp_path / "refused").exists()
    out = tmp_path / "ran"
    assert (
        main(["run", str(config), "--plugins", str(plugin_dir), "--out", str(out), "--quiet"]) == 0
    )
    monkeypatch.setenv("EMBEVO_PLUGINS", str(plugin_dir))
    with Store(out) as store:
        validate_experiment(store)
        report = json.loads(json.dumps(build_comparison(store)))  # as report.json holds it
    markdown = comparison_markdown(report, [])
    assert report["task"]["name"] == "clear_task:ClearAhead"
    assert report["task"]["fitness"] == "the front ray's reading summed over the evaluation steps"
    assert report["task"]["slot_range"] == [0.0, 2.0]
    assert report["task"]["validation_range"] == [0.0, 120.0]
    assert "Task: `clear_task:ClearAhead`; fitness: the front ray's reading" in markdown
    assert "a validation fitness in [0, 120] over 120 steps" in markdown


def test_a_task_class_that_lacks_something_is_named_with_its_module(plugins, capsys):
    with pytest.raises(EmbevoError) as error:
        validate({**SMALL, "task": "clear_task:NoReward"})
    text = str(error.value)
    assert (
        "key 'task': task 'clear_task:NoReward' (class 'NoReward' of module 'clear_task')" in text
    )
    assert "lacks 'reward' (a numba function reward(state, i, step) -> float)" in text
    assert "\n" not in text
    assert main(["check", "--task", "clear_task:NoReward"]) == 1
    out = capsys.readouterr().out
    assert "FAIL  attributes:" in out and "lacks 'reward'" in out and "skip  slot" in out
    assert main(["check", "--task", "clear_task:ClearAhead"]) == 0
    out = capsys.readouterr().out
    assert "ok    slot: 2 slots of 20 steps scored" in out and "all 4 checks passed" in out
    assert validate({**SMALL, "task": "clear_task:Attribute"})["arena"] == "maze"
    with pytest.raises(EmbevoError, match="'reward' is function; expected a numba function"):
        validate({**SMALL, "task": "clear_task:NotCompiled"})


def test_the_envs_take_the_same_task(plugins):
    from embevo.sim.gym_env import MazeEnv, MazeVectorEnv
    from embevo.sim.pettingzoo_env import MultiMazeEnv

    env = MazeEnv(task="clear_task:ClearAhead", max_steps=5)
    assert env.arena.name == "field" and env.task.name == "clear-ahead"
    obs, _ = env.reset(seed=1)
    for _ in range(3):
        obs_next, reward, *_ = env.step(np.array([1.0, 0.0]))
        assert reward == pytest.approx(float(obs_next[0]), abs=1e-6)  # the front ray's reading
    vector = MazeVectorEnv(num_envs=3, task="clear_task:ClearAhead")
    obs, _ = vector.reset(seed=2)
    obs, rewards, *_ = vector.step(np.ones((3, 2)) * [1.0, 0.0])
    np.testing.assert_allclose(rewards, obs[:, 0], atol=1e-6)
    swarm = MultiMazeEnv(n_robots=3, task="clear_task:ClearAhead", max_steps=2)
    assert swarm.arena.name == "field"
    swarm.reset(seed=3)
    obs, rewards, *_ = swarm.step({a: np.array([1.0, 0.0]) for a in swarm.agents})
    assert all(rewards[a] == pytest.approx(float(obs[a][0]), abs=1e-6) for a in obs)
    assert MultiMazeEnv(n_robots=2).arena.name == "field"  # 'avoid' in a swarm: the field


def available(name: str) -> None:
    from embevo.sim.tasks import list_tasks

    if name not in list_tasks():
        pytest.skip(f"task {name!r} is not in embevo.sim.tasks yet")


# 'avoid', the default, is every other experiment test's task (tests/experiment/test_runs.py
# and test_swarm.py: across --jobs, checkpoint spacing and a resume). Forage runs as swarms
# (its eaten items are the shared arena's, its energy decides who takes part in exchanges).
SWARMS = {
    "robots": 3,
    "radio_range": 3.0,
    "algorithms": {
        "medea": {"type": "medea"},
        "islands": {"type": "restart", "exchange": "island", "migration_every": 2},
    },
}


@pytest.mark.parametrize("name", BUILTIN_TASKS[1:])
def test_each_shipped_task_is_the_same_across_jobs_and_a_resume(name, tmp_path):
    available(name)
    config = validate({**SMALL, "task": name, **(SWARMS if name == "forage" else {})})
    reference = run(tmp_path / "one", config)
    assert run(tmp_path / "two", config, jobs=2) == reference
    partial = run(tmp_path / "cut", config, stop_after=2)
    planned = len(config.algorithms) * config["runs"] * config["robots"] * config["slots"]
    assert 0 < sum(slots_done for *_, slots_done, _finished in partial["runs"]) < planned
    with Store(tmp_path / "cut") as store:
        execute(store)
    assert results(tmp_path / "cut") == reference
    fitness = np.array([row[3] for row in reference["slots"]])
    lo, hi = get_task(name).fitness_range(config["evaluation_steps"])
    assert np.all((fitness >= lo) & (fitness <= hi)) and fitness.max() > lo


def test_shipped_task_names_are_the_simulators():
    from embevo.sim.tasks import list_tasks

    assert set(list_tasks()) <= set(BUILTIN_TASKS)


def test_the_robot_key_allows_every_preset_of_the_simulator():
    from embevo.parameters import TOP_LEVEL
    from embevo.sim.robot import list_robots

    (robot,) = (k for k in TOP_LEVEL if k.name == "robot")
    assert set(robot.choices) == set(list_robots())


HUNGRY_MODULE = '''
from embevo.sim.tasks import Avoid, EnergyModel


class Fed(Avoid):
    """The paper's task, with an energy model that never runs out in a short run."""

    name = "fed"
    energy = EnergyModel(initial=1.0, maximum=1.0, cost_step=0.0, cost_speed=0.0)


class Starved(Avoid):
    """The same with no energy at all: every robot stops at once."""

    name = "starved"
    energy = EnergyModel(initial=0.0, maximum=1.0, cost_step=0.0, cost_speed=0.0)
'''


def test_a_robot_out_of_energy_takes_no_part_in_medeas_exchange(tmp_path, monkeypatch):
    (tmp_path / "hungry_tasks.py").write_text(HUNGRY_MODULE)
    monkeypatch.setenv("EMBEVO_PLUGINS", str(tmp_path))
    swarm = {
        **SMALL,
        "arena": "field",
        "runs": 1,
        "robots": 4,
        "radio_range": 8.0,  # every robot in range of every other
        "algorithms": {
            "medea": {"type": "medea"},
            "islands": {"type": "restart", "exchange": "island", "migration_every": 2},
        },
    }
    kinds: dict[str, dict[str, list[str]]] = {}
    for name in ("Fed", "Starved"):
        config = validate({**swarm, "task": f"hungry_tasks:{name}"})
        slots = run(tmp_path / name, config)["slots"]
        with Store(tmp_path / name) as store:
            label = {r["run_id"]: r["algorithm"] for r in store.runs()}
        kinds[name] = {"medea": [], "islands": []}
        for row in slots:
            if row[1] >= 1:  # after the first lifetime
                kinds[name][label[row[0]]].append(row[2])
    assert kinds["Fed"]["medea"] and "inactive" not in kinds["Fed"]["medea"]  # they hear
    assert set(kinds["Starved"]["medea"]) == {"inactive"}  # nobody sent, nobody heard
    assert "migrant" in kinds["Fed"]["islands"]  # champions offered and taken
    assert "migrant" not in kinds["Starved"]["islands"]


@pytest.mark.parametrize("name", BUILTIN_TASKS)
def test_each_entry_is_validated_in_a_world_of_its_own(name):
    """The validation of an entry is the same alone or beside others (each from a world
    laid anew: items one ate are there for the next), and lies in the task's range."""
    from embevo.experiment.algorithms import genome_length
    from embevo.experiment.validate import validation_fitness

    available(name)
    task = get_task(name)
    config = validate({**SMALL, "task": name})
    arena, robot = load_arena(config["arena"]), get_robot(config["robot"])
    genomes = np.random.default_rng(8).uniform(-4, 4, (3, genome_length(config.data)))
    brain = {"task": name}
    together = validation_fitness(arena, robot, genomes, steps=30, brain=brain)
    alone = validation_fitness(arena, robot, genomes[2:], steps=30, brain=brain)
    np.testing.assert_array_equal(together[2], alone[0])
    lo, hi = task.fitness_range(30)
    assert together.shape == (3, len(arena.poses))
    assert np.all((together >= lo) & (together <= hi))
