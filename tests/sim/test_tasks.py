"""Tasks by name: the built-ins, a user's class, and the default being today's world."""

from __future__ import annotations

import json

import numpy as np
import pytest

from embevo.errors import EmbevoError
from embevo.sim.tasks import Task, get_task, list_tasks
from embevo.sim.world import BatchWorld


def test_avoid_is_the_default_and_gives_todays_results():
    task = get_task()
    assert task.name == "avoid" and task.arena == "maze" and task.robot == "paper-sim"
    assert task.fitness_range(60) == (0.0, 60.0)
    genomes = np.random.default_rng(3).uniform(-4, 4, (4, 18))
    results = []
    for kind in (None, "avoid"):
        world = BatchWorld("maze", "paper-sim", 4, motor_noise=0.05, task=kind)
        world.reset(world.arena.poses[:4])
        results.append(world.run_slot(genomes, 20, 40))
    np.testing.assert_array_equal(results[0], results[1])
    assert results[0].max() > 0.0


def test_unknown_task_names_the_choices():
    with pytest.raises(EmbevoError, match=r"unknown task 'swim' \(expected one of: avoid"):
        get_task("swim")
    assert "avoid" in list_tasks()


def test_a_users_task_class_is_built_by_name(tmp_path, monkeypatch):
    (tmp_path / "my_tasks.py").write_text(
        "from embevo.sim.tasks import Avoid\n"
        "class Mine(Avoid):\n"
        "    name = 'mine'\n"
        "    def fitness_range(self, steps):\n"
        "        return (0.0, 2.0 * steps)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    task = get_task("my_tasks:Mine")
    assert isinstance(task, Task) and task.name == "mine"
    assert task.fitness_range(10) == (0.0, 20.0)
    with pytest.raises(EmbevoError, match="module 'my_tasks' has no class 'Other'"):
        get_task("my_tasks:Other")


def test_bench_takes_an_arena_a_task_and_an_item_count(capsys):
    from embevo.cli.main import main

    args = ["bench", "--sizes", "2", "--min-time", "0.01", "--repeats", "1", "--json"]
    assert main([*args, "--task", "forage", "--items", "10"]) == 0
    cond = json.loads(capsys.readouterr().out)["conditions"]
    assert (cond["task"], cond["arena"], cond["robot"]) == (
        "forage",
        "forage+10 items",
        "paper-sim-forage",
    )
    assert cond["items"] == 10 and cond["sensors"] == 17
    assert main(["bench", "--items", "-1"]) == 2
    assert "--items: expected a count >= 0, got -1" in capsys.readouterr().err


def test_arenas_lists_the_task_each_arena_is_for(capsys):
    from embevo.cli.main import main

    assert main(["arenas", "--json"]) == 0
    rows = {row["name"]: row for row in json.loads(capsys.readouterr().out)}
    assert rows["forage"]["tasks"] == ["forage"] and rows["forage"]["items"] == 50
    assert rows["lights"]["tasks"] == ["phototaxis"] and rows["lights"]["lights"] == 2
    assert rows["rooms"]["tasks"] == ["explore"] and rows["maze"]["tasks"] == ["avoid"]
