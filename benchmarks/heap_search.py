"""The bisection the heap benchmarks share (run as scripts, they import it from this folder)."""

from __future__ import annotations

from collections.abc import Callable


def smallest_heap(passes: Callable[[int], bool], low: int, high: int) -> int | None:
    """The smallest heap in KB, in 1 KB steps within [low, high], at which `passes(kb)`
    holds, by bisection; None if it fails even at `high`. It assumes that a run that passes
    at some heap passes at every bigger one, which fragmentation can break by a KB."""
    if not passes(high):
        return None
    while low < high:
        middle = (low + high) // 2
        if passes(middle):
            high = middle
        else:
            low = middle + 1
    return low
