"""The real-robot template (robot.py of the bundle): after a reset it replays its journal
and goes on as if uninterrupted; a journal it cannot use stops it with a clear error."""

import importlib.util

import pytest

from embevo.core.adapter import OnlineAdapter
from embevo.core.controller import Perceptron
from embevo.core.online import RestartOnline
from embevo.hil.firmware import ROBOT_TEMPLATE

pytestmark = pytest.mark.usefixtures("frozen_heap")  # (its gc.collect() every slot)


def robot_module(folder, monkeypatch, slots):
    """A fresh import of the template (a rebooted board), on a fake robot in `folder`.

    The fake robot always reads 0.5 on every sensor and moves as commanded, so a slot's
    fitness depends on its genome alone.
    """
    monkeypatch.chdir(folder)
    spec = importlib.util.spec_from_file_location("robot", ROBOT_TEMPLATE)
    robot = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(robot)
    robot.read_sensors = lambda: [0.5] * 8
    robot.set_motors = lambda v, w: (abs(v), abs(w))
    robot.wait_for_next_step = lambda: None
    robot.SLOTS = slots
    return robot


def uninterrupted(slots, params):
    algorithm = RestartOnline(**params)
    adapter = OnlineAdapter(algorithm, Perceptron(8, 2), recovery_steps=60, evaluation_steps=60)
    v = w = 0.0
    while algorithm.slots < slots:
        v, w = (abs(x) for x in adapter.step([0.5] * 8, v, w))
    return algorithm


def test_a_rebooted_robot_goes_on_from_its_journal(tmp_path, monkeypatch):
    first = robot_module(tmp_path, monkeypatch, 12)
    first.run()
    second = robot_module(tmp_path, monkeypatch, 25)
    adapter = second.load()
    assert adapter.algorithm.slots == 12
    second.run()
    rebuilt = second.load().algorithm
    assert rebuilt.slots == 25
    rebuilt.ask()  # as the uninterrupted adapter did at the step that closed slot 24
    assert rebuilt.state_dict() == uninterrupted(25, second.PARAMS).state_dict()


def test_a_journal_of_another_run_is_never_overwritten(tmp_path, monkeypatch):
    robot = robot_module(tmp_path, monkeypatch, 3)
    robot.run()
    journal = tmp_path / robot.JOURNAL
    text = journal.read_text()
    other = robot_module(tmp_path, monkeypatch, 3)
    other.HEADER = other.HEADER.replace("seed=2009", "seed=1")
    with pytest.raises(ValueError, match="is of another run .*delete robot_journal.txt"):
        other.run()
    assert journal.read_text() == text
