# ruff: noqa: UP031, SIM105, SIM115
# embevo on a real robot, with no host: the same OnlineAdapter as in the simulator.
# Fill in read_sensors() and set_motors() for your robot, copy this folder onto the board
# (`mpremote cp -r . :`) and run `import robot; robot.run()` (or call it from main.py in
# place of the hardware-in-the-loop board). Every slot's fitness is appended to a journal on
# the board's filesystem (embevo.core.journal: 26 bytes a slot). After a reset
# the algorithm is rebuilt by replaying the journal, and the run goes on from the start of
# the slot that the reset interrupted.
import gc

from embevo.core import journal
from embevo.core.adapter import OnlineAdapter
from embevo.core.controller import Perceptron
from embevo.core.online import RestartOnline

JOURNAL = "robot_journal.txt"
N_SENSORS = 8
SLOTS = 600  # stop after this many slots (None: run forever)
PARAMS = {"n_genes": 18, "seed": 2009, "hall_of_fame_size": 4, "restart_after": 7}
# The journal's header: a journal of other parameters is not replayed (a new run starts).
HEADER = "robot restart " + " ".join(["%s=%r" % (k, PARAMS[k]) for k in sorted(PARAMS)])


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


def load():
    """The adapter, with its algorithm rebuilt from the journal (a new run if there is none)."""
    algorithm = RestartOnline(**PARAMS)
    try:
        print("resumed after", journal.replay(JOURNAL, HEADER, algorithm), "slots")
    except ValueError as error:
        if not str(error).startswith("no journal"):
            # Another run's journal, or a corrupted one: never overwrite a run silently.
            raise ValueError("%s (delete %s to start a new run)" % (error, JOURNAL)) from None
        print("new run")
        journal.start(JOURNAL, HEADER)
    return OnlineAdapter(
        algorithm, Perceptron(N_SENSORS, 2), recovery_steps=60, evaluation_steps=60
    )


def run():
    adapter = load()
    v = w = 0.0
    while SLOTS is None or adapter.algorithm.slots < SLOTS:
        outputs = adapter.step(read_sensors(), v, w)
        v, w = set_motors(outputs[0], outputs[1])
        if adapter.slot_ended:
            print("slot", adapter.algorithm.slots - 1, adapter.last_event, adapter.last_fitness)
            gc.collect()
            journal.append(JOURNAL, adapter.last_fitness)
        wait_for_next_step()
    set_motors(0.0, 0.0)
