"""The Thymio's variables as the controller sees them, and the simulator preset they match."""

import math

import pytest

from embevo.sim.robot import get_robot
from embevo.thymio.model import (
    CALIBRATION_CM,
    CALIBRATION_PROX,
    MAX_SPEED,
    ThymioModel,
    signed16,
)


def test_nothing_seen_reads_one_and_touching_reads_zero():
    model = ThymioModel()
    assert model.readings([0] * 7) == [1.0] * 7
    assert model.readings([4505, 5000, 4600, 4505, 4505, 4505, 4505]) == [0.0] * 7


def test_a_calibration_point_reads_its_distance_over_the_preset_range():
    model = ThymioModel()
    range_cm = 100 * get_robot("thymio").sensor_ranges[0]
    for cm, prox in zip(CALIBRATION_CM[:-1], CALIBRATION_PROX[:-1], strict=True):
        assert model.readings([prox] * 7)[3] == pytest.approx(cm / range_cm)


def test_readings_fall_as_the_wall_comes_closer():
    model = ThymioModel()
    values = [model.readings([p] * 7)[0] for p in range(0, 4600, 50)]
    assert all(b <= a for a, b in zip(values, values[1:], strict=False))
    assert values[0] == 1.0 and values[-1] == 0.0


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="7 prox"):
        ThymioModel().readings([0] * 8)
    with pytest.raises(ValueError, match="calibration"):
        ThymioModel(calibration=((0, 1, 1), (3, 2, 1)))


def test_speeds_are_the_simulators_normalised_v_and_w():
    robot = get_robot("thymio")
    # straight on at full speed; turning on the spot; backwards (an Aseba word: unsigned)
    assert ThymioModel.speeds(MAX_SPEED, MAX_SPEED) == (1.0, 0.0)
    assert ThymioModel.speeds(-MAX_SPEED & 0xFFFF, MAX_SPEED) == (0.0, 1.0)
    assert ThymioModel.speeds(-250 & 0xFFFF, -250 & 0xFFFF) == (0.5, 0.0)
    # the same formula as the simulator's wheel drive: v / v_max and |w| / w_max
    left, right = 100, 300
    v = (left + right) / 2 / MAX_SPEED * robot.v_max
    w = (right - left) / MAX_SPEED * robot.v_max / robot.axle
    assert ThymioModel.speeds(left, right) == pytest.approx((v / robot.v_max, w / robot.w_max))


def test_targets_round_and_clip():
    assert ThymioModel.targets([1.0, -1.0]) == (500, -500)
    assert ThymioModel.targets([0.3333, 2.0]) == (167, 500)
    assert signed16(65236) == -300 and signed16(300) == 300


def test_the_preset_is_the_robot_the_model_describes():
    robot = get_robot("thymio")
    assert robot.n_sensors == 7 and robot.n_genes == 16 and robot.drive == "wheels"
    front = [round(math.degrees(a)) for a in robot.sensor_angles[:5]]
    assert front == [40, 20, 0, -20, -40]  # prox.horizontal[0..4], left to right
    assert all(abs(math.degrees(a)) > 90 for a in robot.sensor_angles[5:])
    # The calibration's last non-zero point lies inside the preset's range, its zero beyond.
    assert CALIBRATION_CM[-2] / 100 < robot.sensor_ranges[0] <= CALIBRATION_CM[-1] / 100
    assert robot.dt == pytest.approx(0.1)  # 10 Hz, embevo thymio's default rate
