"""The control loop against a scripted robot (no simulator): pauses, stalls, a lost link."""

import pytest

from embevo.hil.host import HilSettings
from embevo.thymio.link import ThymioLinkError, ThymioState
from embevo.thymio.run import ThymioHost

SETTINGS = HilSettings(slots=6, recovery_steps=3, evaluation_steps=5, robot="thymio", seed=7)


class ScriptedThymio:
    """A robot whose readings follow the motor commands it got (`follow="commands"`: a run
    that pauses sees what a run that does not sees) or the reads (`"reads"`: a host that
    stopped and one that resumed see what one host sees). `press` lists the reads at which
    the centre button is down; `lose_at` the read from which the link is lost."""

    def __init__(self, press=(), lose_at=None, follow="commands"):
        self.follow = follow
        self.commands = []
        self.reads = 0
        self.stops = 0
        self.press = set(press)
        self.lose_at = lose_at
        self.motors = (0, 0)

    def read(self):
        self.reads += 1
        if self.lose_at is not None and self.reads >= self.lose_at:
            raise ThymioLinkError("Thymio at tcp test: the link is lost (test)")
        n = len(self.commands) if self.follow == "commands" else self.reads
        left, right = self.motors
        prox = [(37 * n + 500 * k) % 4600 for k in range(7)]
        return ThymioState(prox, left & 0xFFFF, right & 0xFFFF, int(self.reads in self.press))

    def set_motors(self, left, right):
        self.commands.append((left, right))
        self.motors = (left, right)

    def stop(self):
        self.stops += 1
        self.motors = (0, 0)


class FakeClock:
    def __init__(self):
        self.now = 0.0
        self.stall_at = {}  # sleep call index -> extra seconds lost

    def __call__(self):
        return self.now

    def sleep(self, seconds):
        self.now += seconds


def run(robot, settings=SETTINGS, **options):
    clock = FakeClock()
    host = ThymioHost(
        robot, settings, rate=10, clock=clock, sleep=clock.sleep, warn=lambda m: None, **options
    )
    return host, host.run(), clock


def test_a_run_logs_every_slot_and_stops_the_motors():
    robot = ScriptedThymio()
    logged = []
    host, result, clock = run(robot, on_slot=logged.append)
    assert [r.slot for r in result.slots] == list(range(6)) == [r.slot for r in logged]
    assert result.slots[0].event == "initial"
    assert {r.event for r in result.slots} <= {
        "initial",
        "adopted",
        "rejected",
        "reevaluated",
        "restart",
    }
    assert result.steps == 6 * 8 + 1  # the step that closes the last slot sends nothing
    assert len(robot.commands) == result.steps - 1
    assert robot.motors == (0, 0) and robot.stops >= 1
    assert result.hall_of_fame and len(result.hall_of_fame[0]["genome"]) == 16
    assert result.steps_per_second == pytest.approx(10.0)  # on the fake clock


def test_the_centre_button_pauses_and_the_run_goes_on_where_it_was():
    plain = ScriptedThymio()
    _, reference, _ = run(plain)
    robot = ScriptedThymio(press={10, 11, 25})  # held for two reads, then pressed again
    paused = []
    host, result, clock = run(robot, on_pause=paused.append)
    assert paused == [True, False]
    assert result.trace() == reference.trace()
    assert robot.commands == plain.commands
    assert robot.reads == plain.reads + 25 - 10  # the reads while paused drove nothing
    assert result.steps_per_second == pytest.approx(10.0)  # paused time left out


def test_a_button_held_at_the_start_is_no_press():
    robot = ScriptedThymio(press={1, 2})
    host, result, _ = run(robot)
    assert host.pauses == 0 and len(result.slots) == 6


def test_a_stalled_loop_is_said_and_the_schedule_restarts():
    robot = ScriptedThymio()
    clock = FakeClock()
    calls = {"n": 0}

    def slow_sleep(seconds):
        calls["n"] += 1
        clock.now += seconds + (2.0 if calls["n"] == 5 else 0.0)  # one step 2 s late

    warnings = []
    host = ThymioHost(robot, SETTINGS, rate=10, clock=clock, sleep=slow_sleep, warn=warnings.append)
    result = host.run()
    assert host.stalls == 1 and "stalled" in warnings[0]
    assert len(result.slots) == 6


def test_a_lost_link_raises_with_the_slots_logged_and_the_motors_asked_to_stop():
    robot = ScriptedThymio(lose_at=30)
    logged = []
    clock = FakeClock()
    host = ThymioHost(
        robot, SETTINGS, rate=10, clock=clock, sleep=clock.sleep, on_slot=logged.append
    )
    with pytest.raises(ThymioLinkError, match="link is lost"):
        host.run()
    assert [r.slot for r in logged] == [0, 1, 2]  # 29 steps: 3 slots of 8 closed
    assert robot.stops >= 1


def test_a_resumed_run_ends_as_an_uninterrupted_one():
    _, reference, _ = run(ScriptedThymio(follow="reads"))
    robot = ScriptedThymio(follow="reads")
    stopped = []

    def stop_after_two(report):
        stopped.append(report)
        if len(stopped) == 2:
            raise KeyboardInterrupt

    clock = FakeClock()
    host = ThymioHost(
        robot, SETTINGS, rate=10, clock=clock, sleep=clock.sleep, on_slot=stop_after_two
    )
    with pytest.raises(KeyboardInterrupt):
        host.run()
    assert robot.motors == (0, 0)
    # The robot is where the first host left it; the run goes on from the last logged slot.
    host = ThymioHost(robot, SETTINGS, rate=10, clock=clock, sleep=clock.sleep)
    result = host.run(resume=stopped)
    assert result.trace() == reference.trace()
