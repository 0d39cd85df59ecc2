"""A fitness of your own: `fitness = "module:function"`, compiled by numba for the slot kernels.

The function is called once per scored step (each step of a slot's evaluation period, after
the robot has moved and sensed), and a slot's fitness is the sum of what it returns:

    def my_fitness(readings, speeds, pose, start, step) -> float

- ``readings``: float64[S], the sensor readings after the move (1 = nothing in range,
  0 = touching);
- ``speeds``: float64[2], the speeds the robot actually moved, normalised by their maxima
  (translational ``|v| / v_max`` and rotational ``|w| / w_max``);
- ``pose``: float64[3], ``x, y`` (metres) and ``heading`` (radians) after the move;
- ``start``: float64[3], the pose at the start of the evaluation period;
- ``step``: int, the index of this scored step in the evaluation period (0 first).

It must compile in numba's nopython mode (plain loops and arithmetic, `math`, numpy
arrays; no Python objects) and must not change its arguments. A plain function is compiled
with `numba.njit(cache=True)` (kept on disk beside its module, so compiled once); an `@njit`
one as it is. The slot drivers built around it are cached on disk too
(`embevo.sim.controllers.cache_name`). The paper's fitness in this form is
`obstacle_avoidance`, the default.
"""

from __future__ import annotations

import inspect
import os
import re
from collections.abc import Callable
from functools import lru_cache
from typing import Any

import numba
import numpy as np
from numba import njit

from embevo.errors import EmbevoError
from embevo.plugins import import_object
from embevo.sim import kernels as K

DEFAULT = "obstacle-avoidance"
SIGNATURE = numba.float64(
    numba.float64[::1], numba.float64[::1], numba.float64[::1], numba.float64[::1], numba.int64
)
_ANSI = re.compile(r"\x1b\[[0-9;]*m")


@njit(cache=True)
def obstacle_avoidance(
    readings: np.ndarray, speeds: np.ndarray, pose: np.ndarray, start: np.ndarray, step: int
) -> float:
    """The paper's fitness, ``V_t * (1 - V_r) * i``, in the user-fitness signature."""
    return K.fitness(speeds[0], speeds[1], readings)


def _numba_reason(error: Exception) -> str:
    """numba's reason in one line: the first line that says what is wrong."""
    lines = [_ANSI.sub("", line).strip() for line in str(error).splitlines()]
    useful = [
        line
        for line in lines
        if line and not line.startswith(("Failed in ", "During: ", "File ", "^", "- argument"))
    ]
    reason = useful[0] if useful else type(error).__name__
    where = next((line for line in lines if line.startswith("File ")), "")
    return f"{reason} ({where})" if where else reason


def _has_file(function: Callable[..., Any]) -> bool:
    """Whether numba can cache `function` on disk: it was defined in a source file."""
    try:
        return os.path.isfile(inspect.getsourcefile(function) or "")
    except TypeError:
        return False


@lru_cache(maxsize=16)
def load_fitness(path: str) -> Callable[..., float]:
    """The compiled fitness that `path` ("module:function", or the default) names."""
    if path == DEFAULT:
        return obstacle_avoidance
    module_name, _, name = path.partition(":")
    function: Any = import_object(
        path, f"fitness {path!r}", f"{DEFAULT!r} or 'module:function', e.g. 'my_task:score'"
    )
    if function is None or not callable(function):
        raise EmbevoError(f"fitness {path!r}: module {module_name!r} has no function {name!r}")
    dispatcher = function if isinstance(function, numba.core.registry.CPUDispatcher) else None
    try:
        if dispatcher is None:  # cached on disk beside its module, as numba does, if it can be
            dispatcher = njit(function, cache=_has_file(function))
        dispatcher.compile(SIGNATURE.args)
    except Exception as error:  # numba's typing and lowering errors, of many classes
        raise EmbevoError(
            f"fitness {path!r} is not numba-compilable as (readings, speeds, pose, start, step)"
            f" -> float: {_numba_reason(error)}"
        ) from None
    returns = dispatcher.overloads[tuple(SIGNATURE.args)].signature.return_type
    if not isinstance(returns, numba.types.Float | numba.types.Integer | numba.types.Boolean):
        raise EmbevoError(f"fitness {path!r} returns {returns}, expected a float")
    return dispatcher
