"""The obstacle-avoidance fitness of docs/algorithms.md, section 5 (after Nolfi & Floreano).

`obstacle_avoidance` is defined in `adapter`, its one user on a board, so that a board's
heap holds one module for both; this module keeps the name where the simulator looks.
"""

from embevo.core.adapter import obstacle_avoidance

__all__ = ["obstacle_avoidance"]
