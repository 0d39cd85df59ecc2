"""The controllers of `embevo.core` (Perceptron, MLP, Elman) as compiled (numba) twins.

A controller is described to the compiled code by a small int64 array, its *spec*:
``[kind, n_layers, size_0, size_1, ..., size_L]`` with ``kind`` one of `PERCEPTRON`,
`MLP`, `ELMAN` and the sizes from the inputs to the outputs (``[8, 2]`` for the perceptron,
``[8, 8, 2]`` for an MLP with hidden=[8], ``[8, 6, 2]`` for an Elman network with
hidden=[6]). Each robot also has a *memory* row (the Elman network's hidden values of the
previous step, then scratch space), which the slot drivers clear at each slot's start.

The slot drivers of each (controller, fitness) pair are cached on disk by numba
(:func:`cache_name`): only the first process ever to run a pair compiles it.

The weight layout, and the order of every sum, are the core's (see `embevo.core.networks`),
so that a genome gives the same outputs bit for bit here and on a board.
"""

from __future__ import annotations

import hashlib
import inspect
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from embevo.errors import EmbevoError

PERCEPTRON = 0
MLP = 1
ELMAN = 2
KINDS = {"perceptron": PERCEPTRON, "mlp": MLP, "elman": ELMAN}
DEFAULT_HIDDEN = {"perceptron": (), "mlp": (8,), "elman": (6,)}
MAX_HIDDEN_LAYERS = 4
MAX_UNITS = 256  # per hidden layer: far beyond what evolves online, small enough to stay fast


def controller_spec(
    kind: str = "perceptron",
    n_inputs: int = 8,
    n_outputs: int = 2,
    hidden: Sequence[int] | None = None,
) -> np.ndarray:
    """The spec array of a controller (see the module docstring), its arguments checked."""
    if kind not in KINDS:
        raise EmbevoError(f"controller must be one of {', '.join(KINDS)}, got {kind!r}")
    sizes = tuple(DEFAULT_HIDDEN[kind] if hidden is None else hidden)
    if kind == "perceptron" and sizes:
        raise EmbevoError(f"a perceptron has no hidden layer; got hidden = {list(sizes)}")
    if kind == "elman" and len(sizes) != 1:
        raise EmbevoError(f"an Elman network has one hidden layer; got hidden = {list(sizes)}")
    if kind == "mlp" and not 1 <= len(sizes) <= MAX_HIDDEN_LAYERS:
        raise EmbevoError(
            f"an MLP has 1 to {MAX_HIDDEN_LAYERS} hidden layers; got hidden = {list(sizes)}"
        )
    for size in sizes:
        if isinstance(size, bool) or not isinstance(size, int) or not 1 <= size <= MAX_UNITS:
            raise EmbevoError(
                f"hidden: each layer size must be an int from 1 to {MAX_UNITS}, got {size!r}"
            )
    layers = (n_inputs, *sizes, n_outputs)
    return np.array([KINDS[kind], len(layers) - 1, *layers], dtype=np.int64)


def spec_genes(spec: np.ndarray) -> int:
    """The genome length of a controller spec."""
    kind, n_layers = int(spec[0]), int(spec[1])
    sizes = [int(s) for s in spec[2 : 3 + n_layers]]
    genes = sum((a + 1) * b for a, b in zip(sizes[:-1], sizes[1:], strict=True))
    if kind == ELMAN:
        genes += sizes[1] * sizes[1]  # the context weights
    return genes


def context_width(spec: np.ndarray) -> int:
    """The length of a robot's memory row: an Elman network's context and its scratch, an
    MLP's two layers of scratch (so that a step allocates nothing), at least 1."""
    if int(spec[0]) == ELMAN:
        return 2 * int(spec[3])
    n_layers = int(spec[1])
    return max(1, 2 * max((int(spec[2 + k]) for k in range(1, n_layers)), default=0))


@njit(cache=True, error_model="numpy")
def _dense(
    genome: np.ndarray,
    base: int,
    src: np.ndarray,
    src_at: int,
    n_in: int,
    dst: np.ndarray,
    dst_at: int,
    n_out: int,
) -> int:
    """``dst[dst_at + u] = tanh(sum_k w * src[src_at + k] + bias)`` for ``n_out`` units whose
    weights follow one another from ``base`` (``n_in``, then the bias); returns the next base.

    Each unit's sum runs in the core's order, but four (then two, then one) units are summed
    side by side: their additions do not wait for one another, so the chain of additions
    costs a unit about a quarter of its latency, and the result is the same, bit for bit."""
    stride = n_in + 1
    u = 0
    while u + 4 <= n_out:
        b1 = base + stride
        b2 = base + 2 * stride
        b3 = base + 3 * stride
        t0 = 0.0
        t1 = 0.0
        t2 = 0.0
        t3 = 0.0
        for k in range(n_in):
            x = src[src_at + k]
            t0 += genome[base + k] * x
            t1 += genome[b1 + k] * x
            t2 += genome[b2 + k] * x
            t3 += genome[b3 + k] * x
        t0 += genome[base + n_in]
        t1 += genome[b1 + n_in]
        t2 += genome[b2 + n_in]
        t3 += genome[b3 + n_in]
        dst[dst_at + u] = math.tanh(t0)
        dst[dst_at + u + 1] = math.tanh(t1)
        dst[dst_at + u + 2] = math.tanh(t2)
        dst[dst_at + u + 3] = math.tanh(t3)
        base += 4 * stride
        u += 4
    while u + 2 <= n_out:
        b1 = base + stride
        t0 = 0.0
        t1 = 0.0
        for k in range(n_in):
            x = src[src_at + k]
            t0 += genome[base + k] * x
            t1 += genome[b1 + k] * x
        t0 += genome[base + n_in]
        t1 += genome[b1 + n_in]
        dst[dst_at + u] = math.tanh(t0)
        dst[dst_at + u + 1] = math.tanh(t1)
        base += 2 * stride
        u += 2
    while u < n_out:
        t0 = 0.0
        for k in range(n_in):
            t0 += genome[base + k] * src[src_at + k]
        t0 += genome[base + n_in]
        dst[dst_at + u] = math.tanh(t0)
        base += stride
        u += 1
    return base


@njit(cache=True, error_model="numpy")
def _recurrent(
    genome: np.ndarray,
    base: int,
    a: np.ndarray,
    a_at: int,
    n_a: int,
    b: np.ndarray,
    b_at: int,
    n_b: int,
    dst: np.ndarray,
    dst_at: int,
    n_out: int,
) -> int:
    """``dst[dst_at + u] = tanh(sum_k w * a[a_at + k] + sum_j w * b[b_at + j] + bias)`` for
    ``n_out`` units whose weights follow one another from ``base`` (``n_a``, ``n_b``, then the
    bias: the core's layout); returns the next base. (An Elman network's hidden layer: ``a`` the readings, ``b`` the context.)

    Units four, two, then one at a time, as in :func:`_dense`."""
    stride = n_a + n_b + 1
    last = n_a + n_b
    u = 0
    while u + 4 <= n_out:
        b1 = base + stride
        b2 = base + 2 * stride
        b3 = base + 3 * stride
        t0 = 0.0
        t1 = 0.0
        t2 = 0.0
        t3 = 0.0
        for k in range(n_a):
            x = a[a_at + k]
            t0 += genome[base + k] * x
            t1 += genome[b1 + k] * x
            t2 += genome[b2 + k] * x
            t3 += genome[b3 + k] * x
        for j in range(n_b):
            x = b[b_at + j]
            t0 += genome[base + n_a + j] * x
            t1 += genome[b1 + n_a + j] * x
            t2 += genome[b2 + n_a + j] * x
            t3 += genome[b3 + n_a + j] * x
        t0 += genome[base + last]
        t1 += genome[b1 + last]
        t2 += genome[b2 + last]
        t3 += genome[b3 + last]
        dst[dst_at + u] = math.tanh(t0)
        dst[dst_at + u + 1] = math.tanh(t1)
        dst[dst_at + u + 2] = math.tanh(t2)
        dst[dst_at + u + 3] = math.tanh(t3)
        base += 4 * stride
        u += 4
    while u + 2 <= n_out:
        b1 = base + stride
        t0 = 0.0
        t1 = 0.0
        for k in range(n_a):
            x = a[a_at + k]
            t0 += genome[base + k] * x
            t1 += genome[b1 + k] * x
        for j in range(n_b):
            x = b[b_at + j]
            t0 += genome[base + n_a + j] * x
            t1 += genome[b1 + n_a + j] * x
        t0 += genome[base + last]
        t1 += genome[b1 + last]
        dst[dst_at + u] = math.tanh(t0)
        dst[dst_at + u + 1] = math.tanh(t1)
        base += 2 * stride
        u += 2
    while u < n_out:
        t0 = 0.0
        for k in range(n_a):
            t0 += genome[base + k] * a[a_at + k]
        for j in range(n_b):
            t0 += genome[base + n_a + j] * b[b_at + j]
        t0 += genome[base + last]
        dst[dst_at + u] = math.tanh(t0)
        base += stride
        u += 1
    return base


@njit(cache=True, error_model="numpy")
def _feed_forward(
    genome: np.ndarray, readings: np.ndarray, spec: np.ndarray, memory: np.ndarray, out: np.ndarray
) -> None:
    """:func:`control` for the perceptron and the MLP (layer by layer through ``memory``)."""
    n_layers = spec[1]
    if n_layers == 1:  # the perceptron (or an MLP without hidden layers): no scratch
        _dense(genome, 0, readings, 0, spec[2], out, 0, spec[3])
        return
    widest = 0
    for k in range(1, n_layers):
        if spec[2 + k] > widest:
            widest = spec[2 + k]
    src = 0  # layer k's values at memory[src:], the next layer's at the other half
    base = _dense(genome, 0, readings, 0, spec[2], memory, 0, spec[3])
    for k in range(1, n_layers - 1):
        dst = widest - src
        base = _dense(genome, base, memory, src, spec[2 + k], memory, dst, spec[3 + k])
        src = dst
    _dense(genome, base, memory, src, spec[1 + n_layers], out, 0, spec[2 + n_layers])


@njit(cache=True, error_model="numpy")
def _elman(
    genome: np.ndarray, readings: np.ndarray, spec: np.ndarray, memory: np.ndarray, out: np.ndarray
) -> None:
    """:func:`control` for the Elman network: the new hidden values into ``memory[h:2h]``
    from the context ``memory[:h]``, which then takes them."""
    h = spec[3]
    base = _recurrent(genome, 0, readings, 0, spec[2], memory, 0, h, memory, h, h)
    for j in range(h):
        memory[j] = memory[h + j]
    _dense(genome, base, memory, 0, h, out, 0, spec[4])


@njit(cache=True, error_model="numpy")
def control(
    genome: np.ndarray, readings: np.ndarray, spec: np.ndarray, memory: np.ndarray, out: np.ndarray
) -> None:
    """The controller's outputs ``out`` for these readings. ``memory`` (`context_width`
    values) holds an Elman network's context, then scratch space: a step allocates nothing."""
    if spec[0] == ELMAN:
        _elman(genome, readings, spec, memory, out)
    else:
        _feed_forward(genome, readings, spec, memory, out)


@njit(cache=True)
def control_batch(
    genomes: np.ndarray, readings: np.ndarray, spec: np.ndarray, contexts: np.ndarray
) -> np.ndarray:
    """The outputs ``(n, n_outputs)`` of each robot's controller on its readings."""
    n = readings.shape[0]
    outputs = np.empty((n, spec[2 + spec[1]]))
    for i in range(n):
        control(genomes[i], readings[i], spec, contexts[i], outputs[i])
    return outputs


# -- the hooks of the slot drivers (`embevo.sim.kernels.compile_drivers`) ----------------------


def controller_hook(spec: np.ndarray) -> Any:
    """The drivers' controller hook for this spec (compiled in as a constant, the network's
    own function chosen here rather than at each step); the robot's context lives in its row
    of ``state.memory``."""
    frozen = np.array(spec, dtype=np.int64)
    network = _elman if int(spec[0]) == ELMAN else _feed_forward

    @njit(error_model="numpy")
    def hook(genomes: np.ndarray, state: Any, i: int, out: np.ndarray) -> None:
        network(genomes[i], state.readings[i], frozen, state.memory[i], out)

    return hook


def reward_hook(fitness: Any) -> Any:
    """The drivers' reward hook around a user fitness of the signature of
    `embevo.sim.user_fitness` (readings, speeds, pose, start, step)."""

    @njit(error_model="numpy")
    def hook(state: Any, i: int, step: int) -> float:
        return fitness(state.readings[i], state.speeds[i], state.pos[i], state.start[i], step)

    return hook


_DRIVERS: dict[tuple, Any] = {}
_HOOK_SOURCES = (
    "controllers.py",
    "user_fitness.py",
    "senses.py",
)  # where the hooks and their callees live


def _source_file(function: Any) -> Path | None:
    """The file a (compiled) function was defined in, or None (a REPL, an ``exec``)."""
    try:
        name = inspect.getsourcefile(getattr(function, "py_func", function))
    except TypeError:
        return None
    return Path(name) if name and Path(name).is_file() else None


def cache_name(spec: np.ndarray, function: Any, reward: Any = None) -> str | None:
    """The name under which the drivers for this controller and fitness (None: the paper's)
    are cached on disk, or None when they cannot be (a fitness that has no source file).
    ``reward``: a task's reward hook in place of a fitness (None: the fitness's).

    numba's cache keeps a driver under its name and notices only a change of the driver's own
    file (kernels.py); the hooks are compiled into it from other files. So the name carries a
    digest of what the hooks are made of: this module and user_fitness.py, and the fitness's
    (or the reward's) own source file and name. (A change in a module that a user's fitness
    imports is not noticed: delete numba's cache files, ``__pycache__/*.nbi``, to recompile.)"""
    digest = hashlib.sha256()
    for name in _HOOK_SOURCES:
        digest.update((Path(__file__).parent / name).read_bytes())
    for hook in (function, reward):
        if hook is None:
            continue
        source = _source_file(hook)
        if source is None:
            return None
        py_func = getattr(hook, "py_func", hook)
        digest.update(f"{py_func.__module__}:{py_func.__qualname__}".encode())
        digest.update(source.read_bytes())
    sizes = "x".join(str(int(s)) for s in spec[2 : 3 + int(spec[1])])
    kind = next(name for name, code in KINDS.items() if code == int(spec[0]))
    origin = "user" if function is not None else ("task" if reward is not None else "paper")
    return f"_{kind}_{sizes}_{origin}_{digest.hexdigest()[:16]}"


def drivers_for(
    spec: np.ndarray, fitness: Any = None, reward: Any = None, objects: bool = False
) -> Any:
    """The compiled slot drivers for a controller spec and a fitness (None or the default
    name: the paper's; else a name "module:function" or a compiled function), or, with no
    fitness given, a task's ``reward`` hook ``reward(state, i, step)`` (None: the paper's).
    The paper's perceptron with the paper's fitness is the kernels' own; any other pair is
    compiled on its first slot and cached on disk under :func:`cache_name` (so that the next
    process loads it in a fraction of a second), unless its hook has no source file.
    ``objects``: the drivers of a world with energy items, lights, energy or coverage (the
    kernels' object variants, `embevo.sim.kernels.OBJECTS`)."""
    from embevo.sim import kernels as K
    from embevo.sim.user_fitness import DEFAULT, load_fitness

    default_fitness = fitness is None or fitness == DEFAULT
    if not default_fitness or reward is K.obstacle_avoidance:
        reward = None
    perceptron = int(spec[0]) == PERCEPTRON or int(spec[1]) == 1
    if perceptron and default_fitness and reward is None:
        return K.OBJECT_DRIVERS if objects else K.DEFAULT_DRIVERS
    function = (
        None
        if default_fitness
        else (load_fitness(fitness) if isinstance(fitness, str) else fitness)
    )
    hook_id = "paper" if function is None else id(function)
    key = (tuple(int(s) for s in spec), hook_id, None if reward is None else id(reward), objects)
    if key not in _DRIVERS:
        name = cache_name(spec, function, reward)
        if function is not None:
            hook = reward_hook(function)
        else:
            hook = K.obstacle_avoidance if reward is None else reward
        _DRIVERS[key] = K.compile_drivers(
            K.perceptron_controller if perceptron else controller_hook(spec),
            hook,
            cache=name is not None,
            suffix=name if name is not None else f"_uncached_{len(_DRIVERS)}",
            objects=objects,
        )
    return _DRIVERS[key]
