"""The floor of a robot-step: the chained variant does the same work as the overlapped one."""

from __future__ import annotations

import math

from embevo.sim.bench import floor_inputs
from embevo.sim.floor import scalar_floor


def test_chained_floor_adds_only_zeros_to_the_same_work() -> None:
    inputs = floor_inputs()
    walled = inputs["hi"] > inputs["lo"]  # a pose without walls sums an infinite gap
    for key in ("poses", "lo", "hi"):
        inputs[key] = inputs[key][walled].copy()
    free = scalar_floor(**inputs)
    assert math.isfinite(free)
    assert scalar_floor(**inputs, chained=True) == free  # zeros added: the same sum, bit for bit
    for key in ("poses", "lo", "hi"):  # other poses: another sum
        inputs[key] = inputs[key][::2].copy()
    assert scalar_floor(**inputs, chained=True) == scalar_floor(**inputs) != free
