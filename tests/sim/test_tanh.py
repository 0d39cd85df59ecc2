"""The kernels' tanh is the maths library's, bit for bit, whichever way it is computed."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from embevo.sim import kernels as K


@njit(cache=False)
def _kernel_tanh(xs: np.ndarray) -> np.ndarray:
    out = np.empty_like(xs)
    for k in range(xs.shape[0]):
        out[k] = K._tanh(xs[k])
    return out


def _bits(values: np.ndarray) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).view(np.uint64)


def test_kernel_tanh_is_libm_tanh_bit_for_bit() -> None:
    rng = np.random.default_rng(28)
    scales = (1e-20, 1e-9, 1e-3, 0.3, 1.0, 3.0, 10.0, 25.0)
    xs = np.concatenate([rng.normal(0.0, s, 20_000) for s in scales])
    edges = [0.0, -0.0, 1.0, 22.0, 2.0**-55, math.inf, 5e-324]
    edges += [math.nextafter(v, d) for v in (1.0, 22.0, 2.0**-55) for d in (0.0, math.inf)]
    xs = np.concatenate([xs, edges, [-v for v in edges]])
    expected = np.array([math.tanh(x) for x in xs])
    assert np.array_equal(_bits(_kernel_tanh(xs)), _bits(expected))


def test_formula_is_chosen_only_where_it_is_libm_tanh() -> None:
    """The import-time probe says yes only where the formula is libm's on fresh arguments."""
    xs = np.random.default_rng(1).uniform(0.0, 30.0, 5_000)
    same = all(K._fdlibm_tanh(x) == math.tanh(x) for x in xs)
    assert K._tanh_by_expm1() == K.TANH_BY_EXPM1
    assert same or not K.TANH_BY_EXPM1
