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
