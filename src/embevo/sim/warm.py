"""Compile the simulator's kernels into numba's disk cache now, not at a first run.

``make venv`` (hence ``make reproduce`` and ``make test``) runs ``python -m embevo.sim.warm``
right after installing, so that the first ``embevo reproduce`` of a fresh clone loads its
kernels from the cache (well under a second) instead of compiling them (several seconds).
It calls every default path once (reset, a slot on one thread and on threads, with and
without a trajectory, a shared arena, the step path) on a tiny world; controllers and
fitnesses other than the defaults are compiled by the run that uses them, as before.
"""

from __future__ import annotations

import sys


def main() -> int:
    """Warm the cache; print what it cost and whether the kernels were already there."""
    from embevo.sim.bench import first_calls

    calls = first_calls()
    how = "were already cached" if calls["from_cache"] else "compiled and cached"
    print(
        f"embevo: simulator kernels {how} ({calls['first_call_s']:.1f} s,"
        f" {calls['first_call_cpu_s']:.1f} s CPU)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
