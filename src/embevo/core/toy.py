"""A toy world in a few lines: a point robot with 8 range sensors in an empty unit box.

For demos and on-board self-tests where no simulator is at hand: it exercises the whole
loop (sensors, controller, fitness, algorithm) with the arithmetic of the core alone.
"""

import math

SENSOR_ANGLES = (0.3, -0.3, 1.2, -1.2, 1.9, -1.9, 2.8, -2.8)


class ToyBox:
    """A robot in the box [0, 1]^2; `step(v, w)` moves it and returns what its sensors see."""

    def __init__(
        self, *, x=0.5, y=0.5, heading=0.0, sensor_range=0.3, v_max=0.02, w_max=0.3, radius=0.03
    ):
        self.x = x
        self.y = y
        self.heading = heading
        self.sensor_range = sensor_range
        self.v_max = v_max
        self.w_max = w_max
        self.radius = radius
        self.readings = [1.0] * len(SENSOR_ANGLES)
        self.translational = 0.0  # the last move's measured speeds, normalised
        self.rotational = 0.0
        self._sense()

    def step(self, v, w):
        """Command translational `v` and rotational `w` in [-1, 1]; returns the new readings."""
        v = max(-1.0, min(1.0, v))
        w = max(-1.0, min(1.0, w))
        step = v * self.v_max
        low = self.radius
        high = 1.0 - self.radius
        nx = min(high, max(low, self.x + step * math.cos(self.heading)))
        ny = min(high, max(low, self.y + step * math.sin(self.heading)))
        moved = math.sqrt((nx - self.x) ** 2 + (ny - self.y) ** 2)
        self.x = nx
        self.y = ny
        self.heading += w * self.w_max
        self.translational = moved / self.v_max
        self.rotational = w
        self._sense()
        return self.readings

    def _sense(self):
        for k in range(len(SENSOR_ANGLES)):
            angle = self.heading + SENSOR_ANGLES[k]
            c = math.cos(angle)
            s = math.sin(angle)
            t = self.sensor_range
            if c > 1e-12:
                t = min(t, (1.0 - self.x) / c)
            elif c < -1e-12:
                t = min(t, -self.x / c)
            if s > 1e-12:
                t = min(t, (1.0 - self.y) / s)
            elif s < -1e-12:
                t = min(t, -self.y / s)
            self.readings[k] = (
                max(0.0, t - self.radius) / (self.sensor_range - self.radius)
                if t < self.sensor_range
                else 1.0
            )
