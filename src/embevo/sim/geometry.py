"""Plain numpy ray casting: the sensor model again, for pictures and as the tests' reference.

Slow but obvious (every ray against every wall, obstacle and other robot), so it is an
independent check of the compiled kernels' broad phase and arithmetic.
"""

from __future__ import annotations

import numpy as np

from embevo.sim.arena import Arena
from embevo.sim.robot import RobotSpec


def ray_distances(
    arena: Arena, robot: RobotSpec, poses: np.ndarray, shared: bool = False
) -> np.ndarray:
    """Distances ``(n, S)`` from each robot's centre along each sensor ray to the first hit.

    A ray that hits nothing within ``radius + range`` gives ``radius + range``. With
    ``shared=True``, the other robots (discs of the same radius) are obstacles too.
    """
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    angles = np.asarray(robot.sensor_angles)
    ranges = np.asarray(robot.sensor_ranges)
    n = poses.shape[0]
    out = np.empty((n, len(angles)))
    walls = arena.walls
    ax, ay = walls[:, 0], walls[:, 1]
    ex, ey = walls[:, 2] - ax, walls[:, 3] - ay
    for i in range(n):
        x, y, heading = poses[i]
        discs = [arena.obstacles]
        if shared and n > 1:
            others = np.delete(poses[:, :2], i, axis=0)
            discs.append(np.column_stack([others, np.full(len(others), robot.radius)]))
        circles = np.concatenate(discs).reshape(-1, 3)
        for k, (angle, sensor_range) in enumerate(zip(angles, ranges, strict=True)):
            dx, dy = np.cos(heading + angle), np.sin(heading + angle)
            best = robot.radius + sensor_range
            den = dx * ey - dy * ex
            with np.errstate(divide="ignore", invalid="ignore"):
                qx, qy = ax - x, ay - y
                t = (qx * ey - qy * ex) / den
                u = (qx * dy - qy * dx) / den
            hit = (den != 0) & (t >= 0) & (u >= 0) & (u <= 1)
            if np.any(hit):
                best = min(best, float(t[hit].min()))
            if circles.shape[0]:
                mx, my = circles[:, 0] - x, circles[:, 1] - y
                b = mx * dx + my * dy
                c = mx * mx + my * my - circles[:, 2] ** 2
                disc = b * b - c
                ok = (disc >= 0) & ~((b < 0) & (c > 0))
                if np.any(ok):
                    tc = np.maximum(b[ok] - np.sqrt(disc[ok]), 0.0)
                    best = min(best, float(tc.min()))
            out[i, k] = best
    return out


def sensor_readings(
    arena: Arena, robot: RobotSpec, poses: np.ndarray, shared: bool = False
) -> np.ndarray:
    """Noise-free normalised readings ``(n, S)``: 1 = nothing in range, 0 = touching."""
    dist = ray_distances(arena, robot, poses, shared=shared)
    ranges = np.asarray(robot.sensor_ranges)
    return np.clip((dist - robot.radius) / ranges, 0.0, 1.0)
