# ruff: noqa: UP031, SIM105, SIM115
# embevo on a real robot, with no host: the same OnlineAdapter as in the simulator.
# Fill in read_sensors() and set_motors() for your robot, copy this folder onto the board
# (`mpremote cp -r . :`) and run `import robot; robot.run()` (or call it from main.py in
# place of the hardware-in-the-loop board). The algorithm state is checkpointed to the
# board's filesystem after every slot (temporary file, then rename): after a reset the run
# goes on where it was.
import gc
import json
import os

from embevo.core.adapter import OnlineAdapter
from embevo.core.controller import Perceptron
from embevo.core.online import OnePlusOneOnline, RestartOnline

CHECKPOINT = "robot_state.json"
TEMPORARY = "robot_state.tmp"
N_SENSORS = 8
SLOTS = 600  # stop after this many slots (None: run forever)


def read_sensors():
    """The 8 distance readings, normalised: 1.0 = nothing in range, 0.0 = touching."""
    raise NotImplementedError("read your robot's 8 distance sensors here")


def set_motors(translational, rotational):
    """Drive with the two controller outputs in [-1, 1] (forward speed, turn rate).

    Return the speeds actually achieved, normalised by their maxima, as (v, w) in [0, 1]
    (from wheel encoders; without them, return (abs(translational), abs(rotational))).
    """
    raise NotImplementedError("command your robot's motors here")


def wait_for_next_step():
    """Pace the loop (the simulator's dt is 0.1 s)."""
    import time

    time.sleep_ms(100) if hasattr(time, "sleep_ms") else time.sleep(0.1)


def new_adapter():
    algorithm = RestartOnline(n_genes=18, seed=2009, hall_of_fame_size=4, restart_after=7)
    return OnlineAdapter(
        algorithm, Perceptron(N_SENSORS, 2), recovery_steps=60, evaluation_steps=60
    )


def load():
    try:
        with open(CHECKPOINT) as f:
            state = json.load(f)
    except (OSError, ValueError):
        return new_adapter()
    classes = {"online": OnePlusOneOnline, "restart": RestartOnline}
    return OnlineAdapter.from_state_dict(state, Perceptron(N_SENSORS, 2), classes)


def save(adapter):
    with open(TEMPORARY, "w") as f:
        json.dump(adapter.state_dict(), f)
    try:
        os.rename(TEMPORARY, CHECKPOINT)
    except OSError:
        os.remove(CHECKPOINT)
        os.rename(TEMPORARY, CHECKPOINT)


def run():
    adapter = load()
    v = w = 0.0
    while SLOTS is None or adapter.algorithm.slots < SLOTS:
        outputs = adapter.step(read_sensors(), v, w)
        v, w = set_motors(outputs[0], outputs[1])
        if adapter.slot_ended:
            print("slot", adapter.algorithm.slots - 1, adapter.last_event, adapter.last_fitness)
            gc.collect()
            save(adapter)
            gc.collect()
        wait_for_next_step()
    set_motors(0.0, 0.0)
