"""`embevo thymio` against Aseba Playground, the Thymio's official simulator: short runs,
the results database, a host killed and resumed, Ctrl-C, the simulator killed mid-run.

Short slots (10 + 10 steps) at 20 Hz: the Playground answers a read in about 30 ms. The
hosts reach Playground through relays (thymio_helpers.AsebaRelay) that keep one
connection to it: Playground 1.6.99 can crash when a killed client's connection is torn
down while another connects, which a real Thymio does not."""

import os
import signal
import subprocess
import sys
import time

import pytest
from thymio_helpers import RelayedPlayground, needs_playground, read_robot, wait_for

from embevo.cli.main import main
from embevo.errors import EmbevoError
from embevo.experiment.store import Store
from embevo.thymio.link import ThymioLink

pytestmark = needs_playground

EVENTS = {"initial", "adopted", "rejected", "reevaluated", "restart"}
SHORT = ["--recovery-steps", "10", "--evaluation-steps", "10", "--rate", "20", "--quiet"]
SHORTER = ["--recovery-steps", "5", "--evaluation-steps", "5", "--rate", "20", "--quiet"]


@pytest.fixture(scope="module")
def playground(tmp_path_factory):
    sim = RelayedPlayground(tmp_path_factory.mktemp("playground"), 4)
    yield sim
    sim.stop()


def start_host(address, *args, sigint_ignored=False):
    """`embevo thymio` in a process of its own (to be killed); `sigint_ignored`: started
    with SIGINT ignored, as a shell without job control starts a background command."""
    return subprocess.Popen(
        [sys.executable, "-m", "embevo.cli.main", "thymio", "--tcp", address, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=(lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
        if sigint_ignored
        else None,
    )


def slots_logged(folder):
    try:
        with Store(folder) as store:
            return sum(r["slots_done"] for r in store.runs())
    except EmbevoError:  # not made yet, or being made
        return 0


def motors_stopped(address):
    state = read_robot(address)
    return state.left_speed == 0 and state.right_speed == 0


def test_a_run_logs_slots_events_and_hall_of_fame_and_leaves_the_motors_at_zero(
    playground, tmp_path, capsys
):
    out = tmp_path / "run"
    address = playground.address(0)
    assert main(["thymio", "--tcp", address, "--slots", "5", *SHORT, "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "5 slots, 101 control steps" in said and "steps/s" in said and "round trip" in said
    with Store(out) as store:
        (run,) = store.runs()
        assert run["algorithm"] == "thymio-restart" and run["finished"]
        rows = store.slot_rows(run["run_id"])
        assert [r[1] for r in rows] == list(range(5))
        assert rows[0][4] == "initial" and {r[4] for r in rows} <= EVENTS
        hall = store.hall_of_fame("thymio-restart")
        assert hall and all(len(e["genome"]) == 16 for e in hall)
        assert store.config()["robot"] == "thymio"
        assert store.get_meta(f"thymio-run:{run['run_id']}") == {"rate": 20.0, "watchdog": 0.5}
    assert motors_stopped(address)


def test_a_config_of_embevo_run_drives_the_thymio(playground, tmp_path, capsys):
    # the config's label, seed stream and controller (an MLP on the 7 inputs)
    from embevo.experiment.seeding import algorithm_seed

    config = tmp_path / "thymio.toml"
    config.write_text(
        'robot = "thymio"\nseed = 11\nslots = 3\nrecovery_steps = 3\nevaluation_steps = 3\n'
        'controller = "mlp"\nhidden = [3]\n[algorithms.mine]\ntype = "online"\n'
    )
    out = tmp_path / "config"
    args = [str(config), "--tcp", playground.address(0), "--rate", "20", "--quiet"]
    assert main(["thymio", *args, "--out", str(out)]) == 0
    with Store(out) as store:
        (run,) = store.runs()
        assert run["algorithm"] == "mine" and run["finished"]
        assert int(run["seed"]) == algorithm_seed(11, "mine", 0)
        assert [r[1] for r in store.slot_rows(run["run_id"])] == [0, 1, 2]
        assert all(len(e["genome"]) == 8 * 3 + 4 * 2 for e in store.hall_of_fame("mine"))


def test_a_killed_host_stops_the_robot_and_resumes(playground, tmp_path, capsys):
    out = tmp_path / "killed"
    address = playground.address(1)
    host = start_host(address, "--slots", "6", *SHORTER, "--out", str(out))
    try:
        wait_for(lambda: slots_logged(out) >= 2, 60, "two slots logged")
        os.kill(host.pid, signal.SIGKILL)
        host.wait(10)
    finally:
        host.kill()
        host.wait()
    # The robot's own watchdog stops it within half a second of the last command.
    wait_for(lambda: motors_stopped(address), 3, "the robot's watchdog to stop the motors")
    with Store(out) as store:
        (run,) = store.runs()
        before = store.slot_rows(run["run_id"])
        assert not run["finished"] and len(before) >= 2
    assert main(["thymio", "--tcp", address, "--resume", str(out), "--quiet"]) == 0
    assert "resuming run 'thymio-restart'" in capsys.readouterr().out
    with Store(out) as store:
        (run,) = store.runs()
        rows = store.slot_rows(run["run_id"])
        assert run["finished"] and [r[1] for r in rows] == list(range(6))
        assert rows[: len(before)] == before
        assert store.hall_of_fame("thymio-restart")
    assert motors_stopped(address)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_and_sigterm_stop_the_motors_at_once(playground, tmp_path, sig):
    out = tmp_path / "interrupted"
    address = playground.address(2)
    # Started with SIGINT ignored, as by a shell without job control (`make test &` in a
    # script): the host still stops at a SIGINT (it used to ignore it then)
    host = start_host(
        address,
        "--slots",
        "50",
        *SHORTER,
        "--watchdog",
        "5",
        "--out",
        str(out),
        sigint_ignored=True,
    )
    try:
        wait_for(lambda: slots_logged(out) >= 1, 60, "a slot logged")
        host.send_signal(sig)
        _, err = host.communicate(timeout=20)
    finally:
        host.kill()
        host.wait()
    assert host.returncode == 130 and "interrupted" in err
    # Stopped by the host itself: the watchdog (5 s here) has not expired yet.
    assert motors_stopped(address)
    assert slots_logged(out) >= 1


def test_the_simulator_killed_mid_run_is_a_clear_error_and_the_run_resumes(tmp_path):
    sim = RelayedPlayground(tmp_path / "sim", 1)
    out = tmp_path / "lost"
    try:
        host = start_host(sim.address(), "--slots", "6", *SHORTER, "--out", str(out))
        try:
            wait_for(lambda: slots_logged(out) >= 2, 60, "two slots logged")
            sim.stop()
            _, err = host.communicate(timeout=30)
        finally:
            host.kill()
            host.wait()
        assert host.returncode == 2
        assert "link is lost" in err and f"embevo thymio --resume {out}" in err
        assert "Traceback" not in err
        done = slots_logged(out)
        assert done >= 2
        sim = RelayedPlayground(tmp_path / "sim2", 1)
        assert main(["thymio", "--tcp", sim.address(), "--resume", str(out), "--quiet"]) == 0
        with Store(out) as store:
            (run,) = store.runs()
            assert run["finished"]
            assert [r[1] for r in store.slot_rows(run["run_id"])] == list(range(6))
    finally:
        sim.stop()


def test_the_centre_button_pauses_the_run_and_it_goes_on_where_it_was(playground, tmp_path):
    out = tmp_path / "paused"
    address, relay = playground.address(3), playground.relays[3]
    link = ThymioLink.tcp(address).open(control=False)
    node, offsets = link.node, dict(link._offset)
    link.close()
    button, motors = offsets["button.center"], offsets["motor.left.target"]

    def press():
        relay.set_variables(node, button, [1])
        time.sleep(0.4)  # held for several control steps: one press
        relay.set_variables(node, button, [0])

    host = start_host(address, "--slots", "4", *SHORTER, "--out", str(out))
    try:
        wait_for(lambda: slots_logged(out) >= 1, 60, "a slot logged")
        press()
        paused_at = slots_logged(out)
        time.sleep(1.5)
        assert slots_logged(out) == paused_at  # the run waits
        recent = [w for t, o, w in relay.writes if o == motors and t > time.monotonic() - 1.0]
        assert recent and all(w == [0, 0] for w in recent)  # motors held at 0
        press()
        said, err = host.communicate(timeout=60)
    finally:
        host.kill()
        host.wait()
    assert host.returncode == 0, err
    assert "paused, motors stopped" in err and "going on" in err
    assert "4 slots, 41 control steps" in said  # no step lost or added by the pause


def test_a_stalled_host_is_said_and_its_run_goes_on(playground, tmp_path):
    out = tmp_path / "stalled"
    host = start_host(playground.address(2), "--slots", "3", *SHORTER, "--out", str(out))
    try:
        wait_for(lambda: slots_logged(out) >= 1, 60, "a slot logged")
        host.send_signal(signal.SIGSTOP)  # a frozen computer: the robot's watchdog acts
        time.sleep(1.5)
        host.send_signal(signal.SIGCONT)
        said, err = host.communicate(timeout=60)
    finally:
        host.kill()
        host.wait()
    assert host.returncode == 0, err
    assert "the loop stalled" in err and "3 slots, 31 control steps" in said
    assert slots_logged(out) == 3


def test_check_prints_the_readings_and_the_round_trip(playground, capsys):
    assert main(["thymio", "--tcp", playground.address(0), "--check"]) == 0
    said = capsys.readouterr().out
    assert "prox.horizontal" in said and "round trip" in said and "control steps/s" in said
