"""Cold start: processes that start at once on an empty numba cache compile each kernel once
(the first holds its compile lock, the others wait and load it), and a kernel already in the
cache is loaded at once, without waiting for another process's compile."""

from __future__ import annotations

import json
import os
import select
import subprocess
import sys

import pytest

pytest.importorskip("fcntl")

# A process that obeys lines on its stdin: "hold K" takes kernel K's compile lock, "release"
# lets it go, "call K" makes the process's first call of K (`first_call`) and prints the
# functions numba compiled for it (numba's compile events).
WORKER = """
import json, sys
import numpy as np
from numba.core import event
from embevo.sim import kernels as K
from embevo.sim.world import compile_lock, first_call
ARGS = {
    "perceptron_batch": (np.zeros((2, 18)), np.zeros((2, 8))),
    "fitness": (0.5, 0.1, np.zeros(8)),
}
compiled = []
class Count(event.Listener):
    def on_start(self, e): pass
    def on_end(self, e): compiled.append(e.data["dispatcher"].py_func.__qualname__)
event.register("numba:compile", Count())
held = None
print("ready", flush=True)
for line in sys.stdin:
    command, _, name = line.split()[0], None, line.split()[-1]
    if command == "hold":
        held = compile_lock(getattr(K, name))
        held.__enter__()
    elif command == "release":
        held.__exit__(None, None, None)
    else:
        compiled.clear()
        first_call(getattr(K, name), *ARGS[name])
    print(json.dumps(compiled if command == "call" else command), flush=True)
"""


class Worker:
    def __init__(self, cache: str) -> None:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        self.process = subprocess.Popen(
            [sys.executable, "-c", WORKER],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        )

    def send(self, line: str) -> None:
        self.process.stdin.write(line + "\n")
        self.process.stdin.flush()

    def answer(self, timeout: float = 120.0) -> object:
        """The next line it prints, as JSON (None if nothing within ``timeout`` seconds)."""
        if not select.select([self.process.stdout], [], [], timeout)[0]:
            return None
        return json.loads(self.process.stdout.readline())

    def ask(self, line: str) -> object:
        self.send(line)
        return self.answer()


def test_a_first_call_compiles_once_and_waits_only_for_what_it_must_compile(tmp_path) -> None:
    one, two = Worker(str(tmp_path)), Worker(str(tmp_path))  # an empty cache
    try:
        assert one.process.stdout.readline().strip() == "ready"
        assert two.process.stdout.readline().strip() == "ready"
        # Both call a kernel at once: one compiles it (and its callees), the other loads it.
        one.send("call perceptron_batch")
        two.send("call perceptron_batch")
        first, second = one.answer(), two.answer()
        assert "perceptron_batch" in first + second
        assert not (first and second)
        # Not cached: a first call waits while another process holds the kernel's lock...
        assert one.ask("hold fitness") == "hold"
        two.send("call fitness")
        assert two.answer(timeout=1.0) is None
        assert one.ask("release") == "release"
        assert "fitness" in two.answer()  # ...then compiles it (nobody had saved it)
        # Cached: a first call loads it at once, though another process holds the lock.
        assert two.ask("hold fitness") == "hold"
        assert one.ask("call fitness") == []
        assert two.ask("release") == "release"
    finally:
        for worker in (one, two):
            worker.process.stdin.close()
            assert worker.process.wait(timeout=60) == 0


# Every shipped path, written apart from embevo.sim.warm's jobs: the functions numba
# compiles for them in a fresh process.
SHIPPED = """
import json
import numpy as np
from numba.core import event
from embevo.sim import BatchWorld, get_robot, load_arena
from embevo.sim.tasks import get_task, list_tasks
compiled = []
class Count(event.Listener):
    def on_start(self, e): pass
    def on_end(self, e): compiled.append(e.data["dispatcher"].py_func.__qualname__)
event.register("numba:compile", Count())
for name in list_tasks():
    task = get_task(name)
    arena, robot = load_arena(task.arena), get_robot(task.robot)
    for n, shared in ((1, False), (3, True)):
        world = BatchWorld(arena, robot, n, shared=shared, task=task)
        world.reset(arena.poses[:n])
        world.run_slot(np.zeros((n, world.n_genes)), 2, 3, trajectory=shared)
        world.step(np.full((n, 2), 0.5))
        world.controller_outputs(np.zeros((n, world.n_genes)))
for controller in ("elman", "mlp"):
    world = BatchWorld("maze", "paper-sim", 2, controller=controller)
    world.reset(world.arena.poses[:2])
    world.run_slot(np.zeros((2, world.n_genes)), 2, 3)
print(json.dumps(compiled))
"""


def test_the_installs_warm_up_leaves_nothing_to_compile_on_the_shipped_paths() -> None:
    """After `python -m embevo.sim.warm` (which the install runs; here it finds its kernels
    cached unless the kernels changed since), a process running each built-in task's
    slots and steps, alone and in a shared arena, and the built-in controllers' slots
    compiles nothing."""
    warm = subprocess.run(
        [sys.executable, "-m", "embevo.sim.warm"], capture_output=True, text=True, check=True
    )
    assert "simulator kernels" in warm.stdout
    done = subprocess.run(
        [sys.executable, "-c", SHIPPED], capture_output=True, text=True, check=True
    )
    assert json.loads(done.stdout.splitlines()[-1]) == []


def test_warm_names_a_wrong_option() -> None:
    for argv in (["--tasks"], ["--processes"], ["--processes", "0"]):
        done = subprocess.run(
            [sys.executable, "-m", "embevo.sim.warm", *argv], capture_output=True, text=True
        )
        assert done.returncode == 2 and done.stdout == ""
        assert done.stderr.count("\n") == 1 and argv[0] in done.stderr
