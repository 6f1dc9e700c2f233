import math

import pytest

from setbased.errors import InvalidParameterError
from setbased.mobile import (
    HEAD_ON_HALF_ANGLE_RAD,
    ObstacleState,
    Situation,
    classify,
    classify_omega,
    colregs_lambda,
    contact_angle,
    less_sharp_lambda,
)

D = math.radians


@pytest.mark.parametrize(
    ("omega_deg", "situation"),
    [
        (0.0, Situation.HEAD_ON),
        (22.0, Situation.HEAD_ON),
        (-22.0, Situation.HEAD_ON),
        (23.0, Situation.CROSSING_FROM_LEFT),
        (112.0, Situation.CROSSING_FROM_LEFT),
        (-23.0, Situation.CROSSING_FROM_RIGHT),
        (-112.0, Situation.CROSSING_FROM_RIGHT),
        (113.0, Situation.OVERTAKING),
        (-113.0, Situation.OVERTAKING),
        (180.0, Situation.OVERTAKING),
    ],
)
def test_omega_sectors_fig_9b(omega_deg, situation):
    assert pytest.approx(D(22.5)) == HEAD_ON_HALF_ANGLE_RAD
    assert classify_omega(D(omega_deg)) is situation


def test_paper_encounters_in_ned():
    # own ship at the origin heading east (psi = pi/2); NED: x north, y east
    head_on = ObstacleState(0.0, 2000.0, 0.0, -1.0, 400.0, 800.0)  # on the path, moving west
    cross = ObstacleState(-450.0, 1000.0, 1.0, 0.0, 400.0, 800.0)  # from the south, heading N
    ahead = ObstacleState(0.0, 1500.0, 0.0, 1.0, 400.0, 800.0)  # ahead, same course, slower
    island = ObstacleState(30.0, 3000.0, 0.0, 0.0, 750.0, 1150.0)
    kw = {"x_m": 0.0, "y_m": 0.0, "psi_rad": math.pi / 2, "speed_mps": 4.0}
    assert contact_angle(0.0, 0.0, cross) == pytest.approx(math.atan2(-1000.0, 450.0))
    for name in ("omega", "bearing"):
        assert classify(name, obstacle=head_on, **kw) is Situation.HEAD_ON
        assert classify(name, obstacle=cross, **kw) is Situation.CROSSING_FROM_RIGHT
        assert classify(name, obstacle=ahead, **kw) is Situation.OVERTAKING
        assert classify(name, obstacle=island, **kw) is Situation.STATIONARY


def test_bearing_classifier_separates_overtaken_from_head_on():
    # a faster ship right behind the own ship on the same course: omega ~ 0 looks "head-on"
    behind = ObstacleState(0.0, -800.0, 0.0, 6.0, 400.0, 800.0)
    kw = {"x_m": 0.0, "y_m": 0.0, "psi_rad": math.pi / 2, "speed_mps": 4.0}
    assert classify("omega", obstacle=behind, **kw) is Situation.HEAD_ON
    assert classify("bearing", obstacle=behind, **kw) is Situation.OVERTAKEN


def test_unknown_classifier():
    obs = ObstacleState(0.0, 100.0, 1.0, 0.0, 1.0, 2.0)
    with pytest.raises(InvalidParameterError, match="colregs_classifier"):
        classify("woerner", x_m=0.0, y_m=0.0, psi_rad=0.0, speed_mps=1.0, obstacle=obs)


def test_lambda_rule_section_6_2():
    for s in (Situation.HEAD_ON, Situation.CROSSING_FROM_RIGHT, Situation.CROSSING_FROM_LEFT):
        assert colregs_lambda(s, 0.0, 0.1, 2.0) == -1  # even when +1 is the gentler turn
    for s in (Situation.OVERTAKING, Situation.STATIONARY):
        assert colregs_lambda(s, 0.0, 0.1, 2.0) == 1
        assert colregs_lambda(s, 0.0, 2.0, -0.1) == -1
    assert less_sharp_lambda(3.1, -3.1, 2.0) == 1  # wrap-around: -3.1 is 0.08 rad from 3.1
