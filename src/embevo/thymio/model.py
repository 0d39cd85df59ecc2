"""The Thymio II as the controller sees it: 7 readings in [0, 1], 2 measured speeds, 2 outputs.

The same numbers as the simulator's ``thymio`` preset (`embevo.sim.robot.THYMIO`), so that
a genome evolved with ``embevo run --set robot=thymio`` drives the robot as it drove the
simulated one:

* ``prox.horizontal[0..6]`` (0 = nothing seen, about 4,500 = touching) becomes the free
  distance beyond the body, through the calibration curve below, divided by the preset's
  sensor range: 1 = nothing in range, 0 = touching.
* ``motor.left.speed`` and ``motor.right.speed`` (Thymio units, signed 16 bits, 500 = full
  speed) become the simulator's measured speeds: ``|l + r| / (2 * 500)`` (translational,
  by the top wheel speed) and ``|r - l| / (2 * 500)`` (rotational, by ``w_max = 2 v_max / axle``).
* The perceptron's two outputs in [-1, 1] are the left and right wheel speeds as fractions
  of the top speed: ``motor.*.target = round(500 * output)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

N_PROX = 7  # prox.horizontal: 5 front (left to right), 2 rear (left, right)
MAX_SPEED = 500  # Thymio units: motor.*.target and motor.*.speed at full speed

# prox.horizontal of the front centre sensor facing a wall `distance` cm beyond the body,
# measured in Aseba Playground 1.6.99 (median of 40 reads; benchmarks/thymio_sensors.py).
# Every sensor, front and rear, follows the same curve. The reading drops from about 1,350
# to 0 between 13 and 14 cm, the Playground sensor's range; a real Thymio's curve is of the
# same shape (docs/commands/thymio.md says how to measure yours).
CALIBRATION_CM = (0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0)  # fmt: skip
CALIBRATION_PROX = (4505, 4488, 4441, 4367, 4267, 4004, 3689, 3347, 3003, 2691, 2395, 2130, 1897, 1691, 1511, 1355, 0)  # fmt: skip


def signed16(value: int) -> int:
    """An Aseba variable (sent as an unsigned 16-bit word) as the signed number it is."""
    value = int(value) & 0xFFFF
    return value - 0x10000 if value >= 0x8000 else value


class ThymioModel:
    """Raw Thymio variables to the controller's inputs and back; see the module docstring.

    `sensor_range`: metres of the simulator preset's sensors (a reading is the free distance
    divided by it). `calibration`: (distances in cm, increasing; prox values, decreasing).
    """

    def __init__(
        self,
        *,
        sensor_range: float | None = None,
        calibration: tuple[Sequence[float], Sequence[float]] = (CALIBRATION_CM, CALIBRATION_PROX),
    ) -> None:
        if sensor_range is None:
            from embevo.sim.robot import THYMIO

            sensor_range = THYMIO.sensor_ranges[0]
        distances = np.asarray(calibration[0], dtype=float)
        values = np.asarray(calibration[1], dtype=float)
        if (
            distances.shape != values.shape
            or len(distances) < 2
            or np.any(np.diff(distances) <= 0)
            or np.any(np.diff(values) >= 0)
        ):
            raise ValueError("calibration: distances must increase and prox values decrease")
        self.sensor_range_cm = 100.0 * float(sensor_range)
        # np.interp wants increasing x: the curve read backwards, prox -> distance.
        self._prox = values[::-1].copy()
        self._cm = distances[::-1].copy()

    def distance_cm(self, prox: float) -> float:
        """The free distance (cm) that a prox.horizontal value stands for (inf: nothing seen)."""
        if prox <= 0:
            return math.inf
        return float(np.interp(prox, self._prox, self._cm))

    def readings(self, prox: Sequence[int]) -> list[float]:
        """The 7 normalised readings (1 = nothing in range, 0 = touching) of prox.horizontal."""
        if len(prox) != N_PROX:
            raise ValueError(f"expected {N_PROX} prox.horizontal values, got {len(prox)}")
        out = []
        for value in prox:
            reading = self.distance_cm(signed16(value)) / self.sensor_range_cm
            out.append(1.0 if reading > 1.0 else max(reading, 0.0))
        return out

    @staticmethod
    def speeds(left: int, right: int) -> tuple[float, float]:
        """(translational, rotational) measured speeds, normalised as the simulator's."""
        left, right = signed16(left), signed16(right)
        return abs(left + right) / (2.0 * MAX_SPEED), abs(right - left) / (2.0 * MAX_SPEED)

    @staticmethod
    def targets(outputs: Sequence[float]) -> tuple[int, int]:
        """motor.left.target and motor.right.target for the controller's two outputs."""
        left, right = (max(-MAX_SPEED, min(MAX_SPEED, round(MAX_SPEED * o))) for o in outputs)
        return int(left), int(right)
