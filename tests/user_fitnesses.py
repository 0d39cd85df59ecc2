"""One user's fitness module for the tests that run a user's fitness (tests/sim and
tests/experiment), written into each test's folder as `my_fitnesses.py`.

Why one text: the slot drivers of a (controller, fitness) pair are cached on disk under a
name made of the fitness module's name and source (`embevo.sim.controllers.cache_name`), so
the tests that run the same pair with this same module compile it once in a suite (seconds
of CPU), the others load it."""

NAME = "my_fitnesses"

SOURCE = """
import math

from numba import njit


def distance(readings, speeds, pose, start, step):
    return math.hypot(pose[0] - start[0], pose[1] - start[1])


@njit
def late(readings, speeds, pose, start, step):
    return float(step)


def untyped(readings, speeds, pose, start, step):
    return {"a": readings}.get("a").nothing


def wordy(readings, speeds, pose, start, step):
    return "far"
"""
