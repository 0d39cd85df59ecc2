"""A fitness of its own for examples/distance.toml: get away from where the evaluation began.

Each scored step earns the straight-line distance (metres) between the robot and the pose
where the slot's evaluation period began, so a slot's fitness is the area under that
distance over the scored steps: a controller that heads off early and keeps going scores
most, one that spins or hugs a wall near its start scores little. Compiled by numba as it
is: plain arithmetic on the arrays embevo passes (docs/platform.md).
"""

import math


def covered(readings, speeds, pose, start, step):
    """The distance from the evaluation period's start pose (readings, speeds, step unused)."""
    return math.hypot(pose[0] - start[0], pose[1] - start[1])
