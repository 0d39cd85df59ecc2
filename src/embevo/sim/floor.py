"""The floor of a robot-step: the least its work can cost on this machine, measured.

A robot-step of the default model (paper-sim robot, perceptron, obstacle-avoidance reward)
must at least: read the walls listed by its grid cell; cast its 8 rays against each of them
(those within reach: per ray and wall, the ray's direction, 2 cross products, 2 divisions,
a selected minimum);
turn the nearest hits into readings (a subtraction and a division per ray); compute the
perceptron (2 x 9 multiply-adds, 2 tanh); turn the outputs into a move along the chord of the
arc (a sin/cos pair at the mid-heading) and test it against each wall's line; turn to the
new heading for the rays (a second sin/cos pair); and score the step (the smallest reading,
2 products). Counted on the maze's real poses (about 1.5 walls per cell), that is about 230
floating-point operations, 2 sin/cos pairs, 2 tanh and about 30 divisions.

:func:`scalar_floor` does exactly that work and nothing else (no collision response, no
noise, no bookkeeping), one robot-step after the other with the standard maths library,
each from a pose recorded in a real slot, so that its walls are the real ones and no step
waits for the one before (the work of consecutive robot-steps overlaps in the core, which
a real robot's steps cannot: each needs the last one's pose). With ``chained=True`` each
step waits for the one before, as a robot's do: its pose is the recorded one plus zero times
the last step's move and nearest reading (a product the compiler must compute, so the work
is the same, in a chain): the least a robot-step costs when its steps cannot overlap, which
is where the slot path runs one robot's steps. ``benchmarks/vector_floor.py`` tries the same
work across SIMD lanes.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def scalar_floor(
    poses: np.ndarray, lo: np.ndarray, hi: np.ndarray, segs: np.ndarray, seg_idx: np.ndarray,
    sensors: np.ndarray, genome: np.ndarray, radius: float, v_max: float, w_max: float,
    dt: float, chained: bool = False,
) -> float:  # fmt: skip
    """The counted work of one robot-step at each pose ``poses[r]`` (walls
    ``seg_idx[lo[r]:hi[r]]``); returns a sum of the results (so that none is left out).
    ``chained``: each step depends on the one before (see the module's doc)."""
    n_sensors = sensors.shape[0]
    best = np.empty(n_sensors)
    total = 0.0
    dep = 0.0  # chained: zero, computed from the last step's results
    for r in range(poses.shape[0]):
        x = poses[r, 0] + dep
        y = poses[r, 1] + dep
        heading = poses[r, 2] + dep
        ch = math.cos(heading)
        sh = math.sin(heading)
        far = 0.0
        for k in range(n_sensors):
            best[k] = radius + sensors[k, 2]
            far = max(far, best[k])
        for j in range(lo[r], hi[r]):
            w = seg_idx[j]
            qx = segs[w, 0] - x
            qy = segs[w, 1] - y
            line = qx * segs[w, 4] + qy * segs[w, 5]
            if line >= far or line <= -far:  # out of the rays' reach
                continue
            ex = segs[w, 2]
            ey = segs[w, 3]
            cross = qx * ey - qy * ex
            for k in range(n_sensors):
                dx = ch * sensors[k, 0] - sh * sensors[k, 1]
                dy = sh * sensors[k, 0] + ch * sensors[k, 1]
                den = dx * ey - dy * ex
                t = cross / den
                u = (qx * dy - qy * dx) / den
                hit = (not t < 0.0) & (t < best[k]) & (u >= 0.0) & (u <= 1.0)
                best[k] = t if hit else best[k]
        nearest = 1.0
        out0 = genome[n_sensors]
        out1 = genome[2 * n_sensors + 1]
        for k in range(n_sensors):
            value = (best[k] - radius) / sensors[k, 2]
            value = 0.0 if value < 0.0 else (1.0 if value > 1.0 else value)
            nearest = value if value < nearest else nearest
            out0 += genome[k] * value
            out1 += genome[n_sensors + 1 + k] * value
        v = math.tanh(out0) * v_max
        turn = math.tanh(out1) * w_max
        mid = heading + 0.5 * turn * dt
        mx = v * dt * math.cos(mid)
        my = v * dt * math.sin(mid)
        gap = math.inf
        for j in range(lo[r], hi[r]):
            w = seg_idx[j]
            s = (x + mx - segs[w, 0]) * segs[w, 4] + (y + my - segs[w, 1]) * segs[w, 5]
            gap = min(gap, abs(s))
        total += gap + abs(v) / v_max * (1.0 - abs(turn) / w_max) * nearest
        if chained:
            dep = (mx + my + nearest) * 0.0
    return total
